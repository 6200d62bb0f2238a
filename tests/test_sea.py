import math
import re

import numpy as np
import pytest

import fshv


@pytest.mark.parametrize("hs, n", [(1.5, 50), (0.5, 1), (3.7, 333)])
def test_hs_and_closed_form_frequencies(hs, n):
    c = fshv.Sea(hs, n_components=n, seed=4).components()
    assert set(c) == {"omega", "amplitude", "phase", "direction"}
    assert abs(4 * math.sqrt(np.sum(c["amplitude"] ** 2) / 2) - hs) < 1e-9
    b = 3.11 / hs**2
    j = np.arange(1, n + 1)
    np.testing.assert_allclose(c["omega"], (b / np.log(n / (j - 0.5))) ** 0.25, rtol=1e-14)
    np.testing.assert_allclose(c["direction"], math.radians(45.0))
    assert np.all((c["phase"] >= 0) & (c["phase"] < 2 * math.pi))


def test_seed_alone_decides_the_phases():
    a = fshv.Sea(1.5, seed=9).components()["phase"]
    b = fshv.Sea(2.5, direction_deg=10, seed=9).components()["phase"]
    c = fshv.Sea(1.5, seed=10).components()["phase"]
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(fshv.Sea(1.5, seed=9).components()["phase"], a)


def test_elevation_over_an_hour_gives_hs():
    sea = fshv.Sea(1.5, n_components=50, seed=2)
    t = np.arange(0.0, 3600.0, 0.05)
    z = sea.elevation(t)
    assert z.shape == t.shape
    assert abs(4 * z.std() / 1.5 - 1) < 0.05
    # Σ a_j cos θ_j at the origin, by hand
    c = sea.components()
    k = c["omega"] ** 2 / 9.81
    x, y, tt = 30.0, -12.0, 7.5
    th = (
        k * (x * np.cos(c["direction"]) + y * np.sin(c["direction"])) - c["omega"] * tt + c["phase"]
    )
    assert abs(sea.elevation(tt, north=x, east=y) - np.sum(c["amplitude"] * np.cos(th))) < 1e-12


def test_from_components_round_trip(golden):
    comp, _ = golden
    sea = fshv.Sea.from_components(
        comp["omega_rad_s"], comp["amplitude_m"], comp["phase_rad"], comp["direction_rad"]
    )
    c = sea.components()
    np.testing.assert_array_equal(c["omega"], comp["omega_rad_s"])
    assert len(sea) == 20
    # golden amplitudes are MODEL.md §8's m0 = A/(4B): the unscaled option reproduces them
    raw = fshv.Sea(1.5, n_components=20, scale_to_hs=False).components()
    np.testing.assert_allclose(raw["amplitude"], comp["amplitude_m"], rtol=1e-14)
    np.testing.assert_allclose(raw["omega"], comp["omega_rad_s"], rtol=1e-14)


def test_spectrum_matches_its_components():
    sea = fshv.Sea(2.0, n_components=200, seed=1)
    w = np.linspace(0.2, 4.0, 4000)
    s = sea.spectrum_density(w)
    assert abs(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(w)) - 2.0**2 / 16) < 2e-3
    js = fshv.Sea(2.0, n_components=100, spectrum="jonswap", tp=7.0)
    assert abs(4 * math.sqrt(np.sum(js.components()["amplitude"] ** 2) / 2) - 2.0) < 1e-9


def test_calm_sea():
    assert len(fshv.Sea(0.0)) == 0
    assert np.all(fshv.Sea(0.0).elevation([0.0, 1.0]) == 0.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(hs=-1.0), "hs"),
        (dict(hs=float("nan")), "hs"),
        (dict(hs=1.0, n_components=0), "n_components"),
        (dict(hs=1.0, n_components=10**7), "n_components"),
        (dict(hs=1.0, spectrum="bretschneider"), "spectrum"),
        (dict(hs=1.0, direction_deg=float("inf")), "direction"),
        (dict(hs=1.0, seed=-1), "seed"),
    ],
)
def test_bad_seas(kwargs, field):
    with pytest.raises(ValueError, match=field):
        fshv.Sea(**kwargs)


def test_bad_components():
    with pytest.raises(ValueError, match="length"):
        fshv.Sea.from_components([1.0, 2.0], [0.1], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="omega"):
        fshv.Sea.from_components([-1.0], [0.1], [0.0], [0.0])
    with pytest.raises(ValueError, match="1-D"):
        fshv.Sea.from_components([[1.0]], [[0.1]], [[0.0]], [[0.0]])
    with pytest.raises(TypeError):
        fshv.Sea(1.0, n_components=2.5)


# --- short-crested and combined seas (MODEL.md §14) ---------------------------------


def sigma_c(c, mu0):
    """Kuik's circular spread and the energy-weighted mean direction, by hand."""
    w = c["amplitude"] ** 2
    z = np.sum(w * np.exp(1j * (c["direction"] - mu0)))
    m1 = abs(z) / np.sum(w)
    return math.sqrt(2 * (1 - m1)), mu0 + np.angle(z)


@pytest.mark.parametrize("spreading", ["cos2", ("cos2s", 1), ("cos2s", 7.5), ["cos2s", 30.0]])
def test_spreading_keeps_hs_and_the_long_crested_phases(spreading):
    long = fshv.Sea(2.0, direction_deg=20.0, n_components=80, seed=5)
    short = fshv.Sea(2.0, direction_deg=20.0, n_components=80, seed=5, spreading=spreading)
    a, b = long.components(), short.components()
    for k in ("omega", "amplitude", "phase"):
        np.testing.assert_array_equal(a[k], b[k])
    assert abs(4 * math.sqrt(np.sum(b["amplitude"] ** 2) / 2) - 2.0) < 1e-12
    assert short.hs == 2.0 and len(np.unique(b["direction"])) == 80
    js = fshv.Sea(1.0, spectrum="jonswap", tp=9.0, spreading=spreading)
    assert abs(4 * math.sqrt(np.sum(js.components()["amplitude"] ** 2) / 2) - 1.0) < 1e-12


def test_sigma_c_of_500_components_is_within_1_percent_and_falls_with_s():
    mu0 = math.radians(250.0)
    last = math.inf
    for s in (1.0, 2.0, 5.0, 10.0, 20.0):
        c = fshv.Sea(1.5, 250.0, 500, seed=3, spreading=("cos2s", s)).components()
        sc, mean = sigma_c(c, mu0)
        assert abs(sc / math.sqrt(2 / (s + 1)) - 1) < 0.01, s
        assert abs(mean - mu0) < 1e-9
        assert sc < last
        last = sc
    c = fshv.Sea(1.5, 250.0, 500, seed=3, spreading="cos2").components()
    sc, mean = sigma_c(c, mu0)
    assert abs(sc / math.sqrt(2 * (1 - 8 / (3 * math.pi))) - 1) < 0.01
    assert abs(mean - mu0) < 1e-9
    # cos2 never sends a component more than 90° off the mean
    assert np.all(np.abs(c["direction"] - mu0) < math.pi / 2)


def test_the_direction_permutation_depends_on_the_seed_alone():
    def order(**kw):
        return np.argsort(fshv.Sea(n_components=40, **kw).components()["direction"])

    a = order(hs=1.0, direction_deg=0.0, seed=8, spreading="cos2")
    np.testing.assert_array_equal(
        a, order(hs=3.0, direction_deg=90.0, seed=8, spreading=("cos2s", 12.0))
    )
    assert not np.array_equal(a, order(hs=1.0, direction_deg=0.0, seed=9, spreading="cos2"))


def test_combine_is_the_union_and_its_hs():
    wind = fshv.Sea(2.0, direction_deg=30.0, seed=1, spreading=("cos2s", 4))
    swell = fshv.Sea(1.0, 100.0, 20, seed=2, spectrum="jonswap", tp=12.0)
    both = fshv.Sea.combine(wind, swell)
    c, w, s = both.components(), wind.components(), swell.components()
    for k in c:
        np.testing.assert_array_equal(c[k], np.concatenate([w[k], s[k]]))
    assert both.hs == fshv._core.hs_from_amplitudes(c["amplitude"])
    assert abs(both.hs - math.sqrt(5.0)) < 1e-12 and len(both) == 70
    assert both.direction_deg == 30.0 and both.spectrum == "combined"
    om = np.linspace(0.2, 3.0, 50)
    np.testing.assert_allclose(
        both.spectrum_density(om), wind.spectrum_density(om) + swell.spectrum_density(om)
    )
    # elevation is the sum of the parts'
    t = np.linspace(0.0, 30.0, 7)
    np.testing.assert_allclose(
        both.elevation(t, 5.0, -3.0), wind.elevation(t, 5.0, -3.0) + swell.elevation(t, 5.0, -3.0)
    )
    assert fshv.Sea.combine(wind) == wind and fshv.Sea.combine(wind, swell) == both
    assert fshv.Sea.combine(fshv.Sea.calm(), swell) == swell
    with pytest.raises(TypeError, match=r"seas\[1\]"):
        fshv.Sea.combine(wind, 3.0)
    with pytest.raises(ValueError, match="at least one"):
        fshv.Sea.combine()


def test_repr_equality_and_pickle_of_spread_and_combined_seas():
    import pickle

    short = fshv.Sea(1.5, 10.0, 30, seed=4, spreading=["cos2s", 5])
    assert repr(short).endswith("spreading=('cos2s', 5.0))") and short.spreading == ("cos2s", 5.0)
    assert "spreading" not in repr(fshv.Sea(1.5))
    assert short != fshv.Sea(1.5, 10.0, 30, seed=4) and short == fshv.Sea(
        1.5, 10.0, 30, seed=4, spreading=("cos2s", 5.0)
    )
    both = fshv.Sea.combine(short, fshv.Sea(0.5, seed=1, spreading="cos2"))
    assert repr(both).startswith("Sea.combine(Sea(hs=1.5") and "'cos2'" in repr(both)
    for sea in (short, both):
        back = pickle.loads(pickle.dumps(sea))
        assert back == sea and repr(back) == repr(sea) and back.hs == sea.hs
    np.testing.assert_array_equal(
        pickle.loads(pickle.dumps(both)).spectrum_density([0.5, 1.0]),
        both.spectrum_density([0.5, 1.0]),
    )


@pytest.mark.parametrize(
    "spreading, error, match",
    [
        (("cos2s", 0.0), ValueError, r"spreading\.s = 0"),
        (("cos2s", -2.0), ValueError, r"spreading\.s = -2"),
        (("cos2s", float("nan")), ValueError, r"spreading\.s = NaN"),
        (("cos2s", 1e5), ValueError, r"spreading\.s = 100000"),
        ("cos3", ValueError, r"spreading = \"cos3\" is unknown"),
        ("cos2s", ValueError, r"spreading = \"cos2s\" needs its exponent"),
        (("cos2", 3.0), ValueError, r"cos2 has no exponent"),
        (("cos2s",), ValueError, r"spreading must be .*\('cos2s',\)"),
        (("cos2s", 1.0, 2.0), ValueError, r"spreading must be"),
        ((3, 1.0), ValueError, r"spreading must be"),
        (("cos2s", "wide"), TypeError, r"spreading\.s must be a real number, got str 'wide'"),
        (("cos2s", True), TypeError, r"spreading\.s must be a real number, got bool"),
        (5.0, TypeError, r"spreading must be None, \"cos2\" or \(\"cos2s\", s\), got 5.0"),
    ],
)
def test_bad_spreading_names_the_field_and_value(spreading, error, match):
    with pytest.raises(error, match=match):
        fshv.Sea(1.0, spreading=spreading)


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(tp=0.0), "tp = 0"),
        (dict(tp=-6.0), "tp = -6"),
        (dict(tp=math.nan), "tp = NaN"),
        (dict(gamma=math.nan), "gamma = NaN"),
        (dict(gamma=0.5), "gamma = 0.5"),
        (dict(gamma=1e300, tp=1e4), "gamma = 1e300"),
    ],
)
def test_the_spectrum_density_refuses_what_the_components_refuse(kw, field):
    from fshv import _core

    for call in (
        lambda: _core.spectrum_density(2.0, [0.5, 1.0], "jonswap", **kw),
        lambda: _core.sea_components(2.0, 0.0, 8, 0, spectrum="jonswap", **kw),
    ):
        with pytest.raises(ValueError, match=re.escape(f"invalid {field}")):
            call()
    with pytest.raises(ValueError, match="invalid omega = NaN"):
        _core.spectrum_density(2.0, [math.nan], "jonswap")


def test_a_calm_jonswap_sea_is_calm_and_a_sea_repr_rebuilds_it():
    from fshv import Sea  # noqa: F401  (eval of the repr)

    assert len(fshv.Sea(0.0, spectrum="jonswap")) == 0  # the derived Tp stays in range
    for s in (
        fshv.Sea(1.0, 100.0, 20, seed=2, spectrum="jonswap", tp=12.0, gamma=1.0),
        fshv.Sea(1.0, scale_to_hs=False),
        fshv.Sea(1.5, spreading="cos2"),
    ):
        assert eval(repr(s)) == s, repr(s)
