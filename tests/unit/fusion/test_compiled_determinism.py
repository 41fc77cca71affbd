"""A kernel compiled afresh gives the same bits as the same kernel loaded from numba's cache.

With the fast-math flag ``reassoc`` the two differed in the last digits (about 1e-8), so the
first run of a clean clone and every later run disagreed and ``sightline audit --rebuild``
reported differences (docs/reliability.md, "Determinism"). Both fusion methods with compiled
kernels run in a fresh copy of the package twice, in new processes: the first compiles every
kernel and writes the cache, the second loads it.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import yaml

from sightline.codehash import module_file

PACKAGE = Path(module_file("sightline")).parent
CONFIG = PACKAGE.parents[1] / "config" / "config.yaml"

SCRIPT = """
import hashlib, sys, yaml
sys.path.insert(0, sys.argv[1])
from sightline.fusion import fuse
from sightline.fusion.synthetic import simulate
rec = simulate("wobble", duration_s=20.0, seed=3)
fusion = yaml.safe_load(open(sys.argv[2]))["fusion"]
h = hashlib.sha256()
for method in ("smoother", "report_ekf"):
    r = fuse(rec.t_s, rec.gyr, rec.acc, rec.mag, {**fusion, "method": method}, rec.declination_deg)
    h.update(r.q.tobytes())
print(h.hexdigest())
"""


def test_fresh_compile_and_cache_load_give_the_same_bits(tmp_path):
    shutil.copytree(PACKAGE, tmp_path / "sightline", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "run.py").write_text(SCRIPT)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(yaml.safe_load(CONFIG.read_text())))

    def digest() -> str:
        cmd = [
            sys.executable,
            str(tmp_path / "run.py"),
            str(tmp_path),
            str(tmp_path / "config.yaml"),
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr[-3000:]
        return proc.stdout.strip()

    fresh = digest()
    assert list((tmp_path / "sightline" / "fusion" / "__pycache__").glob("*.nbi")), "no cache"
    assert digest() == fresh
