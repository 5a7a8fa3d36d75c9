"""Section 5 reproduced: Table 2 within the tolerance the README claims."""

import json

import numpy as np
import pytest

from udewalk.cli import main
from udewalk.experiments.paper import AXES, DESIGNS, PAPER_TABLE2, PaperScenario, reproduce

#: The README claims every Table 2 entry within this relative difference.
TABLE2_TOLERANCE = 0.06


@pytest.fixture(scope="module")
def table2_result():
    return reproduce("table2")


@pytest.mark.parametrize("which", ["exact", "discrete"])
def test_table2_reproduced(table2_result, which):
    rel = table2_result.relative_difference(which)
    for d in DESIGNS:
        for a in AXES:
            assert abs(rel[d][a]) < TABLE2_TOLERANCE, (which, d, a, rel[d][a])


@pytest.mark.parametrize("reading", ["table2", "literal"])
def test_sfc_error_is_quasi_static_disturbance_over_k1(reading):
    """For a 4 rad/s disturbance and k1 >> 16, e ~ -d / k1: e_RMS ~ rms(d) / k1.

    This is why Table 2's SFC row pins k1 near 6.5e3, whatever the other readings.
    """
    result = reproduce(reading)
    for a in AXES:
        run = result.exact["sfc"][a]
        np.testing.assert_allclose(
            run.rms_error(), np.sqrt(np.mean(run.d**2)) / result.gains.k1, rtol=0.05
        )


def test_ude_beats_sfc_by_the_filter_ratio(table2_result):
    """Away from the start, d - d_hat ~ tau d', so e_UDE / e_SFC ~ tau * 4 rad/s."""
    sc = PaperScenario()
    tail = sc.times > 0.1
    ratio = sc.filter_time_constant * sc.disturbance_frequency
    x_ude = table2_result.exact["ude_sfc"]["x"].error[tail]
    y_sfc = table2_result.exact["sfc"]["y"].error[tail]
    # d_x = 200 sin 4t lags into tau * 800 cos 4t, the shape of d_y = 200 cos 4t.
    np.testing.assert_allclose(np.abs(x_ude).max() / np.abs(y_sfc).max(), ratio, rtol=0.1)


def test_json_output(capsys, tmp_path):
    assert main(["paper", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["paper"] == PAPER_TABLE2
    assert set(out["table2"]) == {"sfc", "ude_sfc"}
    assert set(out["table2"]["sfc"]) == {"x", "y"}
    assert out["gains"] == {"k1": 6400.0, "k2": 160.0}
    assert out["tau"] == 0.005
    assert out["reading"] == "table2"
    for name in ("fig3_trajectory.png", "fig4_position.png", "fig5_disturbance.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_literal_reading_selectable(capsys):
    assert main(["paper", "--reading", "literal", "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "reading 'literal'" in text and "k1 = 160000" in text


def test_bad_reading_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["paper", "--reading", "bogus"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bogus" in err


def test_overrides_and_bad_override(capsys):
    assert main(["paper", "--no-figures", "--settling-time", "0.01", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gains"] == {"k1": 160000.0, "k2": 800.0}
    assert main(["paper", "--no-figures", "--settling-time", "-1"]) == 2
    err = capsys.readouterr().err
    assert err == "udewalk paper: error: settling_time=-1.0: must be > 0\n"
