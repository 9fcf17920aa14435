"""Houses: generated procedurally (as `unscene houses`) or loaded from plans."""

import tempfile

from . import _native


def generate(split, count, seed, out=None):
    """Writes `count` house plans of `split` (train, val or test) from the split's stream
    `seed` into `out` (default: a new temporary directory) and returns them as a HouseSet
    (ids(), houses[id], len, in). The plans stay on disk: records name their directory."""
    out = str(out) if out is not None else tempfile.mkdtemp(prefix="unscene-houses-")
    _native.generate_houses(split, count, seed, out)
    return _native.HouseSet(out)


def load(dir):
    """The houses of a directory of *.house.json plans, each built on first use."""
    return _native.HouseSet(str(dir))


def load_house(path):
    """One house from its plan file."""
    return _native.load_house(str(path))
