"""Control laws, one file per family: the sliding-mode laws on the canonical form (5.3),
and Chapter 2's classical laws on the measured state (:mod:`.classical`)."""

from .adaptive import AdaptiveISMC
from .antiwindup import AntiWindupISMC
from .base import Law, LawOutput, SurfaceLaw
from .cascade import CascadeForm, CascadeISMC, CascadeModel
from .classical import (
    LQR,
    CollocatedEnergySwingUp,
    CollocatedPFL,
    EnergySwingUp,
    NonCollocatedPFL,
    StateLaw,
)
from .fosmc import FOSMC
from .ftsmc import FTSMC
from .implicit import ImplicitFOSMC, ImplicitISMC, ImplicitSuperTwisting
from .ismc import ISMC
from .linear import PolePlacement, chain_of_integrators, place_gains
from .super_twisting import SmoothSuperTwisting, SuperTwisting
from .terminal_ismc import TerminalISMC

__all__ = [
    "Law",
    "LawOutput",
    "SurfaceLaw",
    "CascadeForm",
    "CascadeISMC",
    "CascadeModel",
    "FOSMC",
    "SuperTwisting",
    "SmoothSuperTwisting",
    "ISMC",
    "FTSMC",
    "PolePlacement",
    "chain_of_integrators",
    "place_gains",
    "AntiWindupISMC",
    "AdaptiveISMC",
    "TerminalISMC",
    "ImplicitFOSMC",
    "ImplicitISMC",
    "ImplicitSuperTwisting",
    "StateLaw",
    "LQR",
    "CollocatedPFL",
    "NonCollocatedPFL",
    "EnergySwingUp",
    "CollocatedEnergySwingUp",
]
