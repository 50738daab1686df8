"""Getting a packing for a run: cached by its spec hash (generated once)."""
from . import launcher, packing


def ensure_packing(spec: packing.PackingSpec, quiet=True, force=False):
    """Run the genesis if no complete cached run exists; return the loaded Packing."""
    run_dir = launcher.run(spec, quiet=quiet, force=force)
    return packing.load(run_dir)
