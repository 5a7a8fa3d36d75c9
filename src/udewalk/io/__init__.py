"""Files written safely: atomic writes, strict JSON, and the run folder contract.

>>> from udewalk.io import RunFolder, write_json_atomic
>>> folder = RunFolder("out/run", outputs=("summary.json", "trajectory.npz"))  # doctest: +SKIP
>>> folder.check()                       # before any work      # doctest: +SKIP
>>> with folder.running({"robot": "talos"}):                    # doctest: +SKIP
...     folder.write_npz("trajectory.npz", {"t": t})
...     folder.finish({"robot": "talos", "outcome": "completed"})
"""

from udewalk.io.atomic import (
    TEMP_PREFIX,
    atomic_path,
    is_temporary,
    write_bytes_atomic,
    write_json_atomic,
    write_npz_atomic,
    write_text_atomic,
)
from udewalk.io.run_folder import OVERWRITE_POLICIES, RUNNING, RunFolder
from udewalk.io.strict_json import dumps_strict, to_strict_json

__all__ = [
    "OVERWRITE_POLICIES",
    "RUNNING",
    "TEMP_PREFIX",
    "RunFolder",
    "atomic_path",
    "dumps_strict",
    "is_temporary",
    "to_strict_json",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_npz_atomic",
    "write_text_atomic",
]
