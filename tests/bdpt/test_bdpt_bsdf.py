"""BSDFs: sampling matches the density (chi-square), densities integrate to one, and
eval / pdf / sample agree with each other and with reciprocity where it holds."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from bdpt import bsdf

RNG = np.random.default_rng(20240601)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_dirs(n, rng=RNG):
    return _unit(rng.normal(size=(n, 3)))


def _sphere_grid(nt=400, nphi=800):
    """Midpoint quadrature nodes over the sphere: directions and solid-angle weights."""
    ct = 1 - 2 * (np.arange(nt) + 0.5) / nt  # uniform in cos θ: equal-area bands
    phi = 2 * np.pi * (np.arange(nphi) + 0.5) / nphi
    c, p = np.meshgrid(ct, phi, indexing="ij")
    s = np.sqrt(1 - c**2)
    d = np.stack([s * np.cos(p), s * np.sin(p), c], -1).reshape(-1, 3)
    return d, np.full(d.shape[0], 4 * np.pi / d.shape[0])


@pytest.mark.parametrize("wo", [[0, 0, 1], [0.6, 0, 0.8], [0.3, -0.2, -0.9]])
def test_diffuse_pdf_integrates_to_one_on_the_side_of_wo(wo):
    d, dw = _sphere_grid()
    n = np.tile([0.0, 0.0, 1.0], (d.shape[0], 1))
    wo = np.tile(_unit(wo), (d.shape[0], 1))
    p = bsdf.pdf("diffuse", n, wo, d)
    # midpoint rule on 320 000 equal-area cells: error well below 1e-4
    assert abs((p * dw).sum() - 1.0) < 1e-4
    same = np.sign(d[:, 2]) == np.sign(wo[:, 2])
    assert np.all(p[~same] == 0.0)


def test_diffuse_sampling_matches_its_pdf_chi_square():
    """200 000 samples in 10 x 12 bins of (cos θ, φ), expected counts from integrating
    ``pdf`` over each bin; chi-square p-value above 1e-3 (a false alarm 1 time in 1000)."""
    n = 200_000
    normal = _unit([0.3, -0.5, 0.8])
    nn = np.tile(normal, (n, 1))
    wo = np.tile(_unit([0.1, 0.2, 0.9]), (n, 1))
    s = bsdf.sample("diffuse", nn, wo, RNG.random((n, 2)), color=0.5)
    assert s["ok"].all() and not s["delta"].any()
    t, b = _frame(normal)
    local = np.stack([s["wi"] @ t, s["wi"] @ b, s["wi"] @ normal], 1)
    cos = local[:, 2]
    phi = np.arctan2(local[:, 1], local[:, 0]) % (2 * np.pi)
    cb = np.linspace(0, 1, 11)
    pb = np.linspace(0, 2 * np.pi, 13)
    counts, _, _ = np.histogram2d(cos, phi, bins=[cb, pb])
    # expected mass of each bin from the pdf on a fine grid inside it
    fine_c = (np.arange(200) + 0.5) / 200
    fine_p = 2 * np.pi * (np.arange(240) + 0.5) / 240
    cc, pp = np.meshgrid(fine_c, fine_p, indexing="ij")
    ss = np.sqrt(1 - cc**2)
    dirs = (np.cos(pp)[..., None] * ss[..., None] * t + np.sin(pp)[..., None] * ss[..., None] * b
            + cc[..., None] * normal).reshape(-1, 3)
    dens = bsdf.pdf("diffuse", np.tile(normal, (dirs.shape[0], 1)),
                    np.tile(_unit([0.1, 0.2, 0.9]), (dirs.shape[0], 1)), dirs)
    mass = dens.reshape(200, 240) * (1 / 200) * (2 * np.pi / 240)  # dω = dcosθ dφ
    expected = mass.reshape(10, 20, 12, 20).sum(axis=(1, 3))
    expected *= n / expected.sum()
    assert abs(mass.sum() - 1) < 1e-3
    chi2 = stats.chisquare(counts.ravel(), expected.ravel())
    assert chi2.pvalue > 1e-3, chi2
    # weight = f |cos| / pdf, the albedo for a Lambertian surface
    f = bsdf.evaluate("diffuse", nn, wo, s["wi"], color=0.5)
    np.testing.assert_allclose(f * np.abs(cos)[:, None] / s["pdf"][:, None], s["weight"],
                               rtol=1e-12)
    np.testing.assert_allclose(s["weight"], 0.5)


def _frame(n):
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    t = _unit(np.cross(n, a))
    return t, np.cross(n, t)


def test_diffuse_reciprocity_and_two_sidedness():
    n = _random_dirs(1000)
    a, b = _random_dirs(1000), _random_dirs(1000)
    f_ab = bsdf.evaluate("diffuse", n, a, b, color=(0.2, 0.4, 0.6))
    f_ba = bsdf.evaluate("diffuse", n, b, a, color=(0.2, 0.4, 0.6))
    np.testing.assert_array_equal(f_ab, f_ba)
    same = np.sign(np.einsum("ij,ij->i", n, a)) == np.sign(np.einsum("ij,ij->i", n, b))
    expect = np.tile(np.array([0.2, 0.4, 0.6]) / np.pi, (same.sum(), 1))
    np.testing.assert_allclose(f_ab[same], expect)
    assert np.all(f_ab[~same] == 0)
    # flipping the normal changes nothing
    np.testing.assert_array_equal(bsdf.evaluate("diffuse", -n, a, b, color=0.3),
                                  bsdf.evaluate("diffuse", n, a, b, color=0.3))


def test_mirror_reflects_with_its_reflectance_and_has_no_density():
    n = _random_dirs(500)
    wo = _random_dirs(500)
    s = bsdf.sample("mirror", n, wo, RNG.random((500, 2)), color=(0.9, 0.8, 0.7))
    cos = np.einsum("ij,ij->i", n, wo)
    np.testing.assert_allclose(s["wi"], 2 * cos[:, None] * n - wo, atol=1e-12)
    assert s["delta"].all() and s["ok"].all()
    np.testing.assert_allclose(s["weight"], np.tile([0.9, 0.8, 0.7], (500, 1)))
    np.testing.assert_allclose(s["pdf"], np.abs(cos))  # the delta factor: |cos θ_i|
    # a delta BSDF evaluates to zero everywhere: connections never land on it
    assert np.all(bsdf.evaluate("mirror", n, wo, s["wi"]) == 0)
    assert np.all(bsdf.pdf("mirror", n, wo, s["wi"]) == 0)


def test_fresnel_known_values():
    assert bsdf.fresnel(1.0, 1.5) == pytest.approx(0.04, abs=1e-12)
    assert bsdf.fresnel(1.0, 1 / 1.5) == pytest.approx(0.04, abs=1e-12)
    crit = np.sqrt(1 - (1 / 1.5) ** 2)  # cos of the critical angle inside glass
    assert bsdf.fresnel(crit - 1e-9, 1 / 1.5) == 1.0
    assert bsdf.fresnel(crit + 1e-6, 1 / 1.5) < 1.0
    assert bsdf.fresnel(0.0, 1.5) == pytest.approx(1.0)
    # Brewster's angle: the p-polarised part vanishes, F = r_s² / 2
    tb = np.arctan(1.5)
    ci, ct = np.cos(tb), np.cos(np.pi / 2 - tb)
    rs = (ci - 1.5 * ct) / (ci + 1.5 * ct)
    assert bsdf.fresnel(ci, 1.5) == pytest.approx(rs**2 / 2, rel=1e-12)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_dielectric_reflects_with_probability_fresnel_and_obeys_snell(side):
    """Reflection frequency against F: a binomial test at 1e-4 (40 000 draws per angle).
    Refracted directions obey Snell's law and reverse back to wo."""
    ior = 1.5
    normal = np.array([0.0, 0.0, 1.0])
    for theta in (0.1, 0.7, 1.2):
        wo = np.array([np.sin(theta), 0.0, side * np.cos(theta)])
        n = 40_000
        s = bsdf.sample("dielectric", np.tile(normal, (n, 1)), np.tile(wo, (n, 1)),
                        RNG.random((n, 2)), ior=ior)
        eta = ior if side > 0 else 1 / ior
        F = bsdf.fresnel(np.cos(theta), eta)
        refl = s["wi"][:, 2] * side > 0
        assert stats.binomtest(int(refl.sum()), n, F).pvalue > 1e-4
        assert s["delta"].all()
        if F < 1:
            t = s["wi"][~refl][0]
            sin_i, sin_t = np.sin(theta), np.hypot(t[0], t[1])
            assert sin_i * (1 if side > 0 else ior) == pytest.approx(
                sin_t * (ior if side > 0 else 1), rel=1e-12)
            # reversibility: refracting the refracted direction gives wo back
            back = bsdf.sample("dielectric", [normal], [t], [[0.999999, 0.5]], ior=ior)
            np.testing.assert_allclose(back["wi"][0], wo, atol=1e-12)


def test_dielectric_total_internal_reflection():
    wo = np.array([np.sin(1.0), 0.0, -np.cos(1.0)])  # inside, beyond the critical angle
    s = bsdf.sample("dielectric", np.tile([0, 0, 1.0], (100, 1)), np.tile(wo, (100, 1)),
                    RNG.random((100, 2)), ior=1.5)
    assert np.all(s["wi"][:, 2] < 0)
    np.testing.assert_allclose(s["weight"], 1.0)


def test_dielectric_radiance_and_importance_weights_are_adjoint():
    """Refraction is not symmetric: radiance entering a denser medium is scaled by
    (η_o/η_t)², importance is not (Veach 1997, Sec. 5.2). So the radiance weight of
    wo -> wi times η_t²/η_o² is the importance weight of the reverse event wi -> wo, and
    the delta factors of the two directions follow the étendue: η² |cos| is the same."""
    ior = 1.5
    normal = np.array([0.0, 0.0, 1.0])
    for theta in (0.2, 0.6, 1.0):
        wo = np.array([np.sin(theta), 0.0, np.cos(theta)])
        u = [[0.999, 0.3]]  # above F: refract
        rad = bsdf.sample("dielectric", [normal], [wo], u, ior=ior, radiance=True)
        imp = bsdf.sample("dielectric", [normal], [wo], u, ior=ior, radiance=False)
        wi = rad["wi"][0]
        np.testing.assert_allclose(rad["weight"] * ior**2, imp["weight"], rtol=1e-12)
        back = bsdf.sample("dielectric", [normal], [wi], u, ior=ior, radiance=False)
        np.testing.assert_allclose(back["weight"], imp["weight"], rtol=1e-12)
        F = bsdf.fresnel(np.cos(theta), ior)
        assert rad["pdf"][0] == pytest.approx((1 - F) * ior**2 * abs(wi[2]), rel=1e-12)
        assert back["pdf"][0] == pytest.approx((1 - F) * abs(wo[2]), rel=1e-12)


def test_bad_material_name():
    with pytest.raises(ValueError, match="'metal' is not a valid material type"):
        bsdf.sample("metal", [[0, 0, 1]], [[0, 0, 1]], [[0.5, 0.5]])


def test_cos_sin_2pi_matches_extended_precision_at_every_quarter_turn():
    """The azimuth of every diffuse bounce and emission: the reduction to the nearest
    quarter turn is exact, so the error is the polynomials' and the rounding of
    x π/2 — within 2e-16 of cos and sin of 2π u in 80-bit arithmetic (the tolerance
    allows 1 ulp of 1 beyond that, and a sign or quadrant mistake is O(1))."""
    edges = np.array([k / 8 for k in range(8)], float)
    u = np.concatenate([RNG.random(20000), edges, np.nextafter(edges[1:], 0),
                        np.nextafter(edges, 1), [np.nextafter(1.0, 0)]])
    got = np.array([bsdf.cos_sin_2pi(x) for x in u])
    turn = u.astype(np.longdouble) * (2 * np.longdouble("3.14159265358979323846264338327950"))
    want = np.stack([np.cos(turn), np.sin(turn)], -1)
    assert float(np.abs(got - want).max()) < 2e-16 + 2.0**-52
