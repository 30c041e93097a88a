"""Small packed pots shared by the pot, drop and sensor tests (packed once per test session)."""
import functools

from potcal.model.pot import build_pot, read_pot


@functools.lru_cache(maxsize=None)
def _small_pot_dir(n, seed, root):
    d = f"{root}/pot-{n}-{seed}"
    build_pot(d, n_particles=n, seed=seed)
    return d


def small_pot(tmp_path_factory, n=150, seed=3):
    """(folder, (x, radius, info)) of a coarse pot of n spheres."""
    root = str(tmp_path_factory.getbasetemp())
    d = _small_pot_dir(n, seed, root)
    return d, read_pot(d)
