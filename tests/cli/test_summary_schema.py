"""Every walk summary has the same keys on every plant and controller, each documented.

Two walks of the small humanoid through the CLI (an SFC walk on the LIPM plant, a
UDE+SFC walk in MuJoCo): the key sets are equal, a key that does not apply is null
(IK figures in MuJoCo, inverse-dynamics, torque and contact figures on the LIPM,
the estimation error of the SFC, which has no estimate), and ``docs/summary.md``
documents every key.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest

from .conftest import run_cli, strict_loads

pytestmark = pytest.mark.slow

DOCS = Path(__file__).resolve().parents[2] / "docs" / "summary.md"
PUSH_N, PUSH_S = 2.0, 0.1  # [N], [s]: fy=2 for 0.1 s


def _walk(tmp_path: Path, plant: str, controller: str) -> dict[str, Any]:
    out = tmp_path / f"{plant}-{controller}"
    result = run_cli(
        "walk", "--robot", "small_humanoid", "--steps", "2", "--plant", plant,
        "--controller", controller, "--push", f"t=1,fy={PUSH_N},duration={PUSH_S}",
        "--no-plots", "--no-replay", "--out", str(out), timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary: dict[str, Any] = strict_loads((out / "summary.json").read_text())
    return summary


def _documented_keys() -> set[str]:
    """The backticked names in the first column of the walk tables of docs/summary.md."""
    walk_part = DOCS.read_text().split("# `summary.json` of a push")[0]
    keys: set[str] = set()
    for line in walk_part.splitlines():
        if line.startswith("| `"):
            keys.update(re.findall(r"`([a-z0-9_]+)`", line.split("|")[1]))
    return keys


@pytest.fixture(scope="module")
def summaries(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Any]]:
    tmp = tmp_path_factory.mktemp("schema")
    return {"lipm": _walk(tmp, "lipm", "sfc"), "mujoco": _walk(tmp, "mujoco", "ude-sfc")}


def test_every_plant_has_the_same_keys_and_the_docs_name_them(
    summaries: dict[str, dict[str, Any]],
) -> None:
    lipm, mujoco = summaries["lipm"], summaries["mujoco"]
    assert set(lipm) == set(mujoco)
    undocumented = set(lipm) - _documented_keys()
    assert not undocumented, f"keys missing from docs/summary.md: {sorted(undocumented)}"


def test_keys_that_do_not_apply_are_null(summaries: dict[str, dict[str, Any]]) -> None:
    lipm, mujoco = summaries["lipm"], summaries["mujoco"]
    for key in ("ik_com_error_max_m", "ik_ms_median"):  # the IK runs on the LIPM plant only
        assert lipm[key] > 0.0 and mujoco[key] is None, key
    for key in ("id_com_error_max_m", "id_ms_median"):  # the inverse dynamics in MuJoCo only
        assert lipm[key] is None and mujoco[key] > 0.0, key
    for key in ("torque_limit_violations", "friction_cone_violations", "cop_min_margin_m",
                "push_force_rms_error_n", "real_time_factor", "min_leg_distance_m"):  # fmt: skip
        assert lipm[key] is None and mujoco[key] is not None, key
    assert lipm["fell"] is False and mujoco["fell"] is False
    # The SFC has no estimate: no estimation error, but the true disturbance's RMS,
    # F/m for 0.1 s of the plan's ticks: (F/m) sqrt(0.1 s / plan duration).
    assert lipm["d_hat_rms_error"] is None
    expected = PUSH_N / lipm["mass_kg"] * math.sqrt(PUSH_S / lipm["duration_s"])
    assert lipm["d_rms"] == pytest.approx(expected, rel=0.02)
    assert 0.0 < mujoco["d_hat_rms_error"] < mujoco["d_rms"]  # UDE+SFC estimates d
