"""RoomNav episodes: generated with `unscene episodes`' rules, loaded and saved as its files."""

from . import _native


def generate(houses, count, seed, house_ids=None):
    """`count` episodes over `houses` (a HouseSet; round robin over house_ids, default all)."""
    return _native.generate_episodes(houses, count, seed, house_ids)


def load(path):
    """Episodes from a .json or .json.gz file; errors name the file, episode and field."""
    return _native.load_episodes(str(path))


def save(episodes, path):
    """Writes episodes as `unscene episodes` does (gzip for a .gz name), atomically."""
    _native.save_episodes(list(episodes), str(path))
