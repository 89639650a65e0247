"""Is this interpreter one irb140 can set itself up on?  `make` runs it before creating .venv/.

Prints one line saying which Python it found and what to install, and exits 1, when the Python is
too old or cannot make a virtual environment with pip in it (Debian and Ubuntu ship `venv` and
`ensurepip` in a separate package, python3-venv). Written for any Python 3, old ones included, so
that it can say what is wrong instead of failing on syntax.
"""
import sys

SUPPORTED = ((3, 11), (3, 12), (3, 13))  # the lines the lock is checked on (.ci/check_lock.py)


def problem():
    found = "Python %d.%d.%d at %s" % (sys.version_info[0], sys.version_info[1], sys.version_info[2],
                                        sys.executable)
    if tuple(sys.version_info[:2]) < SUPPORTED[0]:
        return ("irb140 needs Python 3.11, 3.12 or 3.13, found %s: install one (Debian 12: apt install "
                "python3 python3-venv) and run make again, or name it with make PYTHON=/path/to/python3.11" % found)
    try:
        import venv  # noqa: F401
        import ensurepip
        ensurepip.version()
    except Exception:  # ImportError, or Debian's stub without the bundled pip wheel
        minor = "python3.%d-venv" % sys.version_info[1]
        return ("%s cannot create a virtual environment with pip (no venv/ensurepip): install it "
                "(Debian/Ubuntu: apt install python3-venv, or %s) and run make again" % (found, minor))
    return None


def main():
    quiet = "--quiet" in sys.argv
    message = problem()
    if message:
        if not quiet:
            sys.stderr.write("make: " + message + "\n")
        return 1
    if tuple(sys.version_info[:2]) > SUPPORTED[-1] and not quiet:
        sys.stderr.write("make: note: Python %d.%d is newer than the lines irb140 is tested on (3.11-3.13); "
                         "going on\n" % tuple(sys.version_info[:2]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
