"""Model vocabulary: inertias, elements, excitations, networks and the papers' presets."""

from .elements import *  # noqa: F401,F403
from .excitations import *  # noqa: F401,F403
from .network import Inertia, Model  # noqa: F401
from .parameters import ParameterSpec, Preset  # noqa: F401
from .presets import PRESETS, build_preset, get_preset  # noqa: F401
