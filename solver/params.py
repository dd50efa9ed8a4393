"""The kernels' parameters: one typed record, built once per run from its RunConfig."""

from __future__ import annotations

from typing import NamedTuple

from .codes import CONTACT_LAWS, INTEGRATORS
from .config import RunConfig


class Params(NamedTuple):
    """Scalar parameters of a run, SI units; the kernels read them by name."""

    d: float  #: disk diameter [m]
    mass: float  #: disk mass [kg]
    k1: float  #: loading stiffness K1 [N/m]
    k2: float  #: unloading stiffness K2 [N/m]
    plastic: float  #: 1 - K1/K2 [-]
    period: float  #: cell period L = W d [m]
    n_wall: int  #: wall disks per row W [-]
    u: float  #: imposed horizontal speed of the top block [m/s]
    m_top: float  #: top block mass [kg]
    g: float  #: gravity on the top block [m/s^2]
    g_disks: float  #: gravity on the free disks [m/s^2] (0 in the thesis)
    dt: float  #: time step [s]
    law: int  #: contact law, codes.LAW_*
    integrator: int  #: integrator, codes.INT_*
    free_flight: bool  #: jump across contact-free stretches
    overlap_max: float  #: largest overlap treated as valid [m]
    y_ceiling: float  #: top-block height above which the block has flown off [m]
    profile_dt: float  #: simulated time between profile samples [s]
    bin_h: float  #: profile bin height [m]
    skin: float  #: neighbour-list skin [m]; also bounds free-flight jumps
    verlet_list: bool  #: a cell-built Verlet list (else the static all-pairs list)
    x_floor: float  #: x offset of the floor row [m] (0 in the thesis scene)
    parts: int  #: disk index ranges evaluated separately (see solver.forces)
    reach: float  #: largest contact distance, the largest diameter (1 + w) d [m]
    mu_p: float  #: particle friction coefficient [-] (0: smooth disks)
    k_t: float  #: tangential stiffness [N/m] (pairs of diameter-d disks)


def make_params(config: RunConfig) -> Params:
    """The parameter record of `config`."""
    p = config.particles
    d = p.diameter
    return Params(
        d=d,
        mass=p.mass,
        k1=p.k_load,
        k2=p.k2,
        plastic=1.0 - p.k_load / p.k2,
        period=config.scene.width * d,
        n_wall=config.scene.width,
        u=config.shear_speed,
        m_top=config.top_mass,
        g=config.drive.gravity,
        g_disks=config.drive.gravity if config.drive.gravity_on_disks else 0.0,
        dt=config.step,
        law=CONTACT_LAWS[config.numerics.contact_law],
        integrator=INTEGRATORS[config.numerics.integrator],
        free_flight=config.numerics.free_flight,
        overlap_max=config.numerics.overlap_limit * d,
        y_ceiling=config.ceiling_d * d,
        profile_dt=config.run.profile_every,
        bin_h=config.run.profile_bin * d,
        skin=config.numerics.skin * d,
        verlet_list=config.search == "cell_list",
        x_floor=0.0,
        parts=config.partitions,
        reach=config.spacing_d * d,
        mu_p=p.friction,
        k_t=p.kt,
    )
