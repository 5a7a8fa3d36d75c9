"""RunFolder: checks before work, summary first and last, stale files, deferred signals."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from udewalk.errors import InvalidParameterError
from udewalk.io import RunFolder, write_bytes_atomic

OUTPUTS = ("summary.json", "trajectory.npz", "*.png", "replay.html")


def _summary(folder: Path) -> dict[str, object]:
    data: dict[str, object] = json.loads((folder / "summary.json").read_text())
    return data


def test_check_accepts_a_new_nested_folder_and_creates_nothing(tmp_path: Path) -> None:
    RunFolder(tmp_path / "a" / "b").check()
    assert list(tmp_path.iterdir()) == []


def test_check_refuses_an_existing_file(tmp_path: Path) -> None:
    file = tmp_path / "f"
    file.write_text("x")
    with pytest.raises(InvalidParameterError, match="existing file") as info:
        RunFolder(file).check()
    assert info.value.name == "out"


def test_check_refuses_a_path_inside_a_file(tmp_path: Path) -> None:
    file = tmp_path / "f"
    file.write_text("x")
    with pytest.raises(InvalidParameterError, match="inside .*which is a file"):
        RunFolder(file / "sub" / "deeper").check()


@pytest.mark.parametrize("path", ["/proc/udewalk-x", "/sys/udewalk-x"])
def test_check_refuses_an_unwritable_folder(path: str) -> None:
    if not Path(path).parent.is_dir():
        pytest.skip(f"no {Path(path).parent}")
    with pytest.raises(InvalidParameterError, match="cannot be written"):
        RunFolder(path).check()


def test_refuse_policy_refuses_a_previous_run(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path, outputs=OUTPUTS, overwrite_policy="refuse")
    folder.check()
    (tmp_path / "summary.json").write_text("{}")
    with pytest.raises(InvalidParameterError, match="previous run"):
        folder.check()


def test_summary_first_and_last(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path, outputs=OUTPUTS)
    with folder.running({"robot": "r"}):
        assert _summary(tmp_path) == {"robot": "r", "outcome": "running"}
        folder.write_npz("trajectory.npz", {"t": [0.0]})
        folder.finish({"robot": "r", "outcome": "completed", "x": float("nan")})
    assert _summary(tmp_path) == {"robot": "r", "outcome": "completed", "x": None}


def test_finish_refuses_running(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    with pytest.raises(InvalidParameterError, match="final outcome"), folder.running({}):
        folder.finish({"outcome": "running"})
    assert _summary(tmp_path)["outcome"] == "error"


def test_an_exception_ends_the_summary_with_error(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    with pytest.raises(InvalidParameterError), folder.running({"robot": "r"}):
        raise InvalidParameterError("body", "nosuchbody", "unknown body")
    summary = _summary(tmp_path)
    assert summary["outcome"] == "error"
    assert summary["failure"] == {
        "type": "InvalidParameterError",
        "message": "body='nosuchbody': unknown body",
    }


def test_stale_outputs_removed_user_files_kept(tmp_path: Path) -> None:
    for name in ("com.png", "replay.html", "trajectory.npz", "notes.txt", "extra.csv"):
        (tmp_path / name).write_text("old")
    (tmp_path / ".udewalk-tmp.trajectory.npz.abc.tmp.npz").write_text("half")
    previous = {"files": {"x": str(tmp_path / "extra.csv")}}
    (tmp_path / "summary.json").write_text(json.dumps(previous))
    folder = RunFolder(tmp_path, outputs=OUTPUTS)
    with folder.running({}):
        assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "summary.json"]
        folder.write_npz("trajectory.npz", {"t": [0.0]})
        folder.finish({"outcome": "completed"})
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "notes.txt",
        "summary.json",
        "trajectory.npz",
    ]


def test_a_signal_ends_the_summary_with_interrupted(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    with pytest.raises(KeyboardInterrupt), folder.running({"robot": "r"}):
        os.kill(os.getpid(), signal.SIGTERM)
    summary = _summary(tmp_path)
    assert summary["outcome"] == "interrupted"
    assert summary["failure"] == {"signal": "SIGTERM", "message": "interrupted by SIGTERM"}
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_signal_while_finalizing_waits_for_the_final_summary(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    with pytest.raises(KeyboardInterrupt), folder.running({"robot": "r"}):
        with folder.finalizing():
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGTERM)
            write_bytes_atomic(tmp_path / "x.bin", b"x")  # not cut
            folder.finish({"robot": "r", "outcome": "completed"})
        # deferred signals raise once the run is over, not here
        folder.finish({"robot": "r", "outcome": "completed", "files": ["x.bin"]})
    assert _summary(tmp_path)["files"] == ["x.bin"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_second_signal_after_the_first_is_deferred(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    with pytest.raises(KeyboardInterrupt), folder.running({}):
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            os.kill(os.getpid(), signal.SIGINT)  # during the cleanup: deferred
            folder.finish({"outcome": "interrupted"})
            raise
    assert _summary(tmp_path)["outcome"] == "interrupted"


def test_finalizing_alone_defers_then_raises(tmp_path: Path) -> None:
    folder = RunFolder(tmp_path)
    done = []
    with pytest.raises(KeyboardInterrupt), folder.finalizing():
        os.kill(os.getpid(), signal.SIGINT)
        done.append(True)
    assert done == [True]
