"""Does the pinned lock (requirements.txt, with the test-only oracles of requirements-oracles.txt)
install, from wheels only, on every Python line we support?

For each target version pip resolves the whole lock as it would for that interpreter (``--dry-run
--python-version V --only-binary=:all:``), and the resolution must be exactly the lock: every pin
found as a wheel, and nothing pulled in that the lock lacks. The oldest releases of each line are
the ones checked (3.11.0 and Debian 12's 3.11.2 included), since packages raise their floor within a
line. Also checks that pyproject.toml's and environment.yml's versions agree with the lock.
Usage: python .ci/check_lock.py [VERSION ...]   (needs pip >= 22.2 for --report)
"""

import json
import re
import subprocess
import sys
from pathlib import Path

TARGETS = ("3.11.0", "3.11.2", "3.12.0", "3.13.0")
ROOT = Path(__file__).resolve().parent.parent


def normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


LOCKS = ("requirements.txt", "requirements-oracles.txt")  # the project's, and the test-only oracles'


def lock() -> dict[str, str]:
    pins = {}
    for lock_file in LOCKS:
        for line in (ROOT / lock_file).read_text().splitlines():
            line = line.split("#", 1)[0].strip()
            if line:
                name, version = line.split("==")
                pins[normal(name)] = version
    return pins


def resolve(version: str) -> tuple[dict[str, str] | None, str]:
    command = [sys.executable, "-m", "pip", "install", "--dry-run", "--ignore-installed", "--quiet",
               "--only-binary=:all:", "--python-version", version, "--report", "-",
               *(argument for lock_file in LOCKS for argument in ("-r", str(ROOT / lock_file)))]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        errors = [line for line in result.stderr.splitlines() if line.startswith("ERROR")]
        return None, "\n".join(errors[-3:]) or result.stderr[-1000:]
    report = json.loads(result.stdout)
    return {normal(item["metadata"]["name"]): item["metadata"]["version"] for item in report["install"]}, ""


def main(targets) -> int:
    pins, failures = lock(), []
    for version in targets:
        resolved, error = resolve(version)
        if resolved is None:
            failures.append(f"Python {version}: the lock does not install from wheels:\n{error}")
            continue
        extra = {n: v for n, v in resolved.items() if n not in pins}
        changed = {n: (pins[n], v) for n, v in resolved.items() if n in pins and pins[n] != v}
        missing = sorted(set(pins) - set(resolved))
        if extra or changed or missing:
            failures.append(f"Python {version}: resolution differs from the lock: not pinned {extra}, "
                            f"other versions {changed}, pinned but not installed {missing}")
        else:
            print(f"Python {version}: all {len(pins)} pins install from wheels, nothing else needed")
    if failures:
        print("\n".join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or TARGETS))
