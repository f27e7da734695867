"""Output folders that are never stale, partial or silently overwritten.

A command checks its `--out` before any work (`check_out`), writes everything into a staging
folder beside it (`.NAME.partial-PID`, same parent so the final rename stays on one file system,
a name that does not look like a result) and renames that into place only when it is complete
(`StagedFolder.publish`). A command that fails or is interrupted removes its staging folder, so
`--out` is either absent, untouched (what was there before) or complete. An existing non-empty
`--out` is refused unless `force`, which replaces it as a whole: no file of an earlier run
survives.
"""

from __future__ import annotations

import os
import shutil
import signal
from contextlib import contextmanager
from pathlib import Path

from syntrack.errors import UserError

STAGING_MARK = ".partial-"


def default_out(out: Path | None, name: str) -> Path:
    """--out, or runs/NAME when it is not given."""
    return out if out is not None else Path("runs") / name


def check_out(out: Path, force: bool) -> Path:
    """Refuse `out` before any work if it cannot take this command's results.

    Refused: a file (or a file where a parent folder should be), a symbolic link, a folder
    that holds the current folder, and a non-empty folder unless `force`. Returns `out`.
    """
    if out.is_symlink():
        raise UserError(f"--out {out}: is a symbolic link; give the folder it points to")
    for parent in (out, *out.parents):
        if parent.exists():
            if not parent.is_dir():
                raise UserError(f"--out {out}: {parent} is a file, not a folder")
            break
    if Path.cwd().resolve().is_relative_to(out.resolve()):
        raise UserError(f"--out {out}: holds the current folder; choose another folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise UserError(f"--out {out}: exists and is not empty; --force replaces it "
                        "(the whole folder)")
    return out


@contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM for a few renames, so they happen all or not at all."""
    held = {signal.SIGINT, signal.SIGTERM}
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink(missing_ok=True)
    elif path.exists():
        shutil.rmtree(path, ignore_errors=True)


class StagedFolder:
    """A staging folder for `out`: write into `.path`, then `publish()`.

    Use as a context manager: leaving it without `publish()` (an error, an interruption)
    removes the staging folder and any parent folders it had to create. `out` must have
    passed `check_out`.
    """

    def __init__(self, out: Path, force: bool):
        self.out = out
        self.force = force
        self.path = out.parent / f".{out.name}{STAGING_MARK}{os.getpid()}"
        self.published = False
        self._kept = False  # results left in the staging folder for the user
        self._created: list[Path] = []

    def __enter__(self) -> StagedFolder:
        missing = [p for p in reversed(self.out.parents) if not p.exists()]
        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            self._created = missing
            _remove(self.path)  # a leftover of an earlier process with the same id
            self.path.mkdir()
        except OSError as exc:
            raise UserError(f"--out {self.out}: cannot create a folder there: "
                            f"{exc.strerror or exc}") from None
        return self

    def publish(self) -> None:
        """Rename the staging folder into place, replacing `out` as a whole under `force`."""
        old = self.out.parent / f".{self.out.name}.replaced-{os.getpid()}"
        moved = False
        with _signals_held():
            if self.out.is_symlink() or self.out.exists():
                if self.out.is_dir() and not self.out.is_symlink() and not any(
                        self.out.iterdir()):
                    self.out.rmdir()
                elif self.force and self.out.is_dir() and not self.out.is_symlink():
                    _remove(old)
                    os.rename(self.out, old)
                    moved = True
                else:
                    self._kept = True
                    raise UserError(f"--out {self.out}: appeared while this command ran; "
                                    f"its results are in {self.path}")
            try:
                os.rename(self.path, self.out)
            except OSError:
                if moved:
                    os.rename(old, self.out)
                raise
            self.published = True
        if moved:
            _remove(old)

    def discard(self) -> None:
        """Remove the staging folder (and the parents it created, if they are empty)."""
        _remove(self.path)
        for parent in reversed(self._created):
            try:
                parent.rmdir()
            except OSError:
                break

    def __exit__(self, exc_type, exc, tb) -> bool:
        if not self.published and not self._kept:
            self.discard()
        return False
