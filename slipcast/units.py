"""Units and the one out-of-plane thickness convention of the project.

Everything inside the toolkit is SI.  Column and key names carry their unit
(``time_s``, ``Fc_N_per_mm``, ``E_GPa``).

2D-equivalent specimens are one layer of spheres.  A 2D stress or a force per
unit width needs an out-of-plane thickness t.  The project uses ONE
convention, for calibration stresses and cutting forces alike:

    t = Rmin + Rmax      (= 2 x the mean radius of the uniform radius law)

It is a property of the packing spec (not of a particular packing), so two
packings of the same spec share it exactly.  A stress is ``F / (L * t)``;
a cutting force per unit width of cut is ``F / t``; the force on a real tool
of width of cut b is ``(F / t) * b``.
"""

MM = 1e-3
UM = 1e-6
MPA = 1e6
GPA = 1e9
M_PER_MIN = 1.0 / 60.0


def out_of_plane_thickness(r_min_m: float, r_max_m: float) -> float:
    """The declared thickness t (m) of the 2D-equivalent layer."""
    return r_min_m + r_max_m


def stress(force_n: float, length_m: float, thickness_m: float) -> float:
    """2D stress (Pa) of a force acting on a boundary of in-plane length L."""
    return force_n / (length_m * thickness_m)


def force_per_width_n_per_mm(force_n: float, thickness_m: float) -> float:
    """Force per unit width of cut, N/mm."""
    return force_n / thickness_m * MM
