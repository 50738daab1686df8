"""The YADE side: the only package that imports YADE, imported only inside a YADE process.

:mod:`.entry` (run by ``yade_scripts/run.py``) reads a run directory's spec.json and calls
the task its kind registered (slipcast.tasks).  Nothing here starts a process: the
launcher (slipcast.launcher) has built every run a task depends on -- its packing --
before it starts the task's process, and :func:`.specimen.built_packing` only reads it.

Layout: the engine pieces (:mod:`.genesis`, :mod:`.contact_law`, :mod:`.cracks`,
:mod:`.specimen`, :mod:`.stepping`, :mod:`.harness`, :mod:`.entry`) and the tasks of each
run kind (:mod:`.lab` for the laboratory tests, :mod:`.cut`, :mod:`.rest`, :mod:`.bench`,
:mod:`.pair`, :mod:`.selftest`).  A task may import the core and the pure modules of the
application that owns its kind (its spec, geometry, post-processing); nothing outside this
package imports it.
"""
