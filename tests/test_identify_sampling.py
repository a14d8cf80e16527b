"""core/identify/sampling: a frame rate too low for the slosh is refused or warned, never
identified silently at an alias (frames at fs cannot tell f from |k fs - f| or k fs + f)."""

import math

import numpy as np
import pytest

from slosh_cli.core.identify.sampling import SLOSH_MAX_HZ, aliases, check_sampling, frame_rate
from slosh_cli.errors import IdentificationError
from tests.conftest import invoke

TWO_PI = 2 * math.pi


def _times(fs, seconds=10.0, jitter=0.002, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / fs)
    return t + jitter * rng.uniform(-0.5, 0.5, t.size)


def test_the_aliases_are_the_frequencies_that_give_the_same_samples():
    """Brute force: a cosine at f and one at each alias, sampled at fs, are the same samples."""
    fs, f = 8.0, 1.6351
    got = aliases(f, fs)
    assert got == pytest.approx([8 - f]) and SLOSH_MAX_HZ < 8 + f
    k = np.arange(64)
    for g in got:
        np.testing.assert_allclose(np.cos(TWO_PI * g * k / fs), np.cos(TWO_PI * f * k / fs),
                                   atol=1e-9)
    assert aliases(3.37, 30.0) == ()    # 26.6 and 33.4 Hz: no container sloshes there


def test_tank_theory_refuses_an_alias_and_confirms_a_true_slosh():
    t = _times(6.0)
    with pytest.raises(IdentificationError, match="alias at 3.382 Hz, which tank theory's 3.379"):
        check_sampling(t, TWO_PI * 2.62, expected_omega=21.23)
    assert check_sampling(_times(10.0), 21.20, expected_omega=21.23) == ()


def test_without_theory_near_nyquist_is_refused_and_a_plausible_alias_warned():
    with pytest.raises(IdentificationError, match="2.29 times per period at 6 frames/s"):
        check_sampling(_times(6.0, jitter=0.0), TWO_PI * 2.62)
    (warning,) = check_sampling(_times(8.0), TWO_PI * 1.6351)
    assert "40.02 rad/s would look the same" in warning and "30 frames/s" in warning
    assert check_sampling(_times(30.0), 21.2) == ()
    assert frame_rate(_times(30.0)) == pytest.approx(30.0, rel=1e-3)


def test_identify_refuses_a_recording_too_slow_for_its_glass(tmp_path):
    """End to end: slosh synth's glass (tank theory 21.23 rad/s, 3.38 Hz) at 6 frames/s shows it at
    2.63 Hz; the fit alone gave 16.49 +- 0.006 rad/s, exit 0, no warning."""
    rec = tmp_path / "r6"
    assert invoke("synth", rec, "--omega-n", "21.2", "--xi", "0.008", "--fps", "6",
                  "--duration", "20", "--quiet").exit_code == 0
    r = invoke("identify", rec, "--json")
    assert r.exit_code == 2 and r.stdout == ""
    (line,) = r.stderr.splitlines()
    assert line.startswith("error: ") and "which tank theory's 3.379 Hz matches better" in line


def test_a_fast_slosh_just_below_nyquist_is_kept_when_its_alias_is_no_slosh():
    """40 rad/s (6.37 Hz) at 15 fps: 2.36 frames per period, but the alias (8.63 Hz) is faster
    than any container sloshes (SLOSH_MAX_HZ): identified as it is, without a word."""
    assert check_sampling(_times(15.0), 40.0) == ()


def test_tank_theory_matching_nothing_is_warned():
    """50 rad/s at 12 fps with a glass whose tank theory is 21.2 rad/s: found at 25.4, matching
    neither tank theory nor an alias below 7 Hz: exit 0 used to be silent."""
    warnings = check_sampling(_times(12.0), 25.41, expected_omega=21.23)
    assert len(warnings) == 1 and "1.20 x tank theory's (21.23 rad/s)" in warnings[0]
    both = check_sampling(_times(8.0), 10.27, expected_omega=21.23)
    assert len(both) == 2 and "check it against tank theory" not in both[1]


def test_an_alias_nearer_tank_theory_than_the_slosh_found_is_refused_even_inside_the_band():
    """6.6 fps, a glass sloshing at 3.61 Hz (tank theory 3.38 Hz, 7 % off) shows 2.99 Hz, 11.5 %
    from theory: inside the 15 % band, it was accepted silently (18.79 +- 0.014 rad/s for 22.7).
    The alias nearer theory decides; two candidates both near theory are refused as alike."""
    with pytest.raises(IdentificationError, match="its alias at 3.613 Hz, which tank theory"):
        check_sampling(_times(6.6), TWO_PI * 2.99, expected_omega=TWO_PI * 3.379)
    with pytest.raises(IdentificationError, match="are both near tank theory"):
        check_sampling(_times(7.0), TWO_PI * 3.30, expected_omega=TWO_PI * 3.50)
    with pytest.raises(IdentificationError) as err:   # the container was given: no such hint
        check_sampling(_times(6.0, jitter=0.0), TWO_PI * 2.5, expected_omega=TWO_PI * 3.6)
    assert "give the container" not in str(err.value)


def test_below_two_and_a_half_frames_per_period_any_alias_near_theory_is_a_rival():
    """7 fps, a glass sloshing at 3.66 Hz (8 % above tank theory's 3.38) shows 3.34 Hz, 1 % from
    theory; its alias 3.66 Hz is 8 % from it, more than twice as far but inside the band: so near
    the Nyquist limit the two cannot be told apart (20.80 rad/s for 23.0 was accepted silently)."""
    with pytest.raises(IdentificationError, match="are both near tank theory"):
        check_sampling(_times(7.0), TWO_PI * 3.34, expected_omega=TWO_PI * 3.379)
    assert check_sampling(_times(30.0), TWO_PI * 3.34, expected_omega=TWO_PI * 3.379) == ()


def test_no_false_acceptance_over_a_sweep_of_rates_sloshes_and_theory_errors():
    """A sweep: frame rates 6-30 fps, true sloshes 1.5-6 Hz, tank theory such that the truth is
    -14..+14 % off it (the check assumes tank theory within 15 %, THEORY_MATCH): whatever the
    frames show (the frequency folded below Nyquist) is refused, warned, or within 5 % of the
    truth; from 15 fps up no true slosh is refused."""
    bad = []
    for fs in np.arange(6.0, 30.1, 0.5):
        t = _times(float(fs), seconds=4.0, jitter=0.0)
        for f_true in np.arange(1.5, 6.01, 0.1):
            folded = abs(f_true - fs * round(f_true / fs))
            if folded < 0.3:
                continue
            for err in np.arange(-0.14, 0.141, 0.02):
                try:
                    warns = check_sampling(t, TWO_PI * folded, TWO_PI * f_true / (1 + err))
                except IdentificationError:
                    if fs >= 15 and abs(folded - f_true) < 1e-9:   # a true slosh at 15+ fps
                        bad.append(("refused", float(fs), round(float(f_true), 2)))
                    continue
                if not warns and abs(folded - f_true) / f_true > 0.05:
                    bad.append((float(fs), round(float(f_true), 2), round(float(err), 2)))
    assert not bad, bad[:10]
