"""syntrack: trajectory-tracking control of differential-drive robots."""

import hashlib
import os
import sys
from pathlib import Path


def numba_cache_folder() -> str:
    """numba's on-disk cache folder for these sources: keyed by the hash of syntrack's files.

    numba invalidates a cached function only when its own file changes, not when a kernel it
    calls from another module does; keying the whole cache by every source file makes a stale
    compiled loop impossible. Base folder: $NUMBA_CACHE_DIR (unless it already is this folder,
    as in a process started by one that imported syntrack), else $XDG_CACHE_HOME/syntrack.
    """
    digest = hashlib.sha256()
    package = Path(__file__).resolve().parent
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    name = f"numba-{digest.hexdigest()[:16]}"
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "syntrack")
    return base if os.path.basename(base) == name else os.path.join(base, name)


def version() -> str:
    """The installed distribution's version; from pyproject.toml in a source checkout that is
    not installed; else "unknown"."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed_version

    try:
        return installed_version("syntrack")
    except PackageNotFoundError:
        pass
    try:
        import tomllib

        pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
        return str(tomllib.loads(pyproject.read_text())["project"]["version"])
    except (OSError, KeyError, ValueError):
        return "unknown"


def _configure_numba_cache() -> None:
    """Point numba at numba_cache_folder() without importing it (that costs ~0.4 s, and
    `import syntrack` alone needs no compiled code): numba reads $NUMBA_CACHE_DIR when it is
    first imported, which syntrack's kernel modules do after this has run."""
    folder = numba_cache_folder()
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before syntrack
        numba.config.CACHE_DIR = folder
    os.environ["NUMBA_CACHE_DIR"] = folder


_configure_numba_cache()
