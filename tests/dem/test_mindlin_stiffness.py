"""The contact stiffnesses against Hertz and Mindlin's closed forms: for two spheres of one material the
no-slip tangential stiffness over the normal one is 2 (1 - nu) / (2 - nu) (Mindlin 1949), at every overlap,
with the engine's own effective moduli; and the tangential stiffness grows as the contact radius sqrt(R* d)."""
import math

import pytest

from dem.contact_laws import hertz_normal, mindlin_tangential_stiffness
from dem.materials import effective_shear_modulus, effective_youngs_modulus, shear_from_youngs


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.37, 0.49])
@pytest.mark.parametrize("overlap", [1e-7, 3e-5])
def test_mindlin_s_stiffness_ratio_for_one_material(nu, overlap):
    e, radius = 3.8e6, 1.3e-3
    g = shear_from_youngs(e, nu)
    e_star, g_star = effective_youngs_modulus(e, nu, e, nu), effective_shear_modulus(g, nu, g, nu)
    r_star = radius / 2.0
    _, s_n = hertz_normal(e_star, r_star, overlap)
    s_t = mindlin_tangential_stiffness(g_star, r_star, overlap)
    assert s_t / s_n == pytest.approx(2.0 * (1.0 - nu) / (2.0 - nu), rel=1e-12)
    assert s_t == pytest.approx(8.0 * g_star * math.sqrt(r_star * overlap), rel=1e-12)


def test_no_overlap_no_stiffness():
    assert mindlin_tangential_stiffness(1e6, 1e-3, 0.0) == 0.0
    assert mindlin_tangential_stiffness(1e6, 1e-3, -1e-6) == 0.0
