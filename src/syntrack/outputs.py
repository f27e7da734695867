"""Output folders that are never stale, partial or silently overwritten.

A command checks its `--out` before any work (`check_out`), writes everything into a staging
folder beside it (`.NAME.partial-PID`, same parent so the final rename stays on one file system,
a name that does not look like a result) and renames that into place only when it is complete
(`StagedFolder.publish`). A command that fails or is interrupted removes its staging folder, so
`--out` is either absent, untouched (what was there before) or complete. An existing non-empty
`--out` is refused unless `force`, which replaces it as a whole (no file of an earlier run
survives), and only if it looks like a syntrack output folder: `scenario.toml` at its top, which
every `run`, `montecarlo` and `compare` folder has. `--force` never deletes another folder.

A SIGINT or SIGTERM that arrives while `publish` renames is held until the renames and the
removal of the replaced folder are done, then raised; the exception then carries
`published_out` (the complete `--out`), so that a caller can say the results are in place
rather than "nothing was written".
"""

from __future__ import annotations

import os
import shutil
import signal
import threading
from contextlib import contextmanager
from pathlib import Path

from syntrack.errors import UserError

STAGING_MARK = ".partial-"
OUTPUT_MARK = "scenario.toml"  # at the top of every output folder: --force replaces only those


def write_json_whole(path: Path, data) -> None:
    """Write data as JSON to path through a temporary name beside it, renamed into place, so
    that path is never a partial file."""
    import json

    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(path)


def is_output_folder(path: Path) -> bool:
    """Whether `path` is a folder that syntrack wrote (it holds OUTPUT_MARK at its top)."""
    return path.is_dir() and not path.is_symlink() and (path / OUTPUT_MARK).is_file()


def default_out(out: Path | None, name: str) -> Path:
    """--out, or runs/NAME when it is not given."""
    return out if out is not None else Path("runs") / name


def check_out(out: Path, force: bool) -> Path:
    """Refuse `out` before any work if it cannot take this command's results.

    Refused: a file (or a file where a parent folder should be), a symbolic link, a folder
    that holds the current folder, a non-empty folder unless `force`, and under `force` a
    non-empty folder that is not a syntrack output folder (see `is_output_folder`). Returns
    `out`.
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
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise UserError(f"--out {out}: exists and is not empty; --force replaces it "
                            "(the whole folder)")
        if not is_output_folder(out):
            raise UserError(f"--out {out}: exists and is not a syntrack output folder (no "
                            f"{OUTPUT_MARK} in it); --force only replaces a syntrack output "
                            "folder: choose another --out")
    return out


@contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM for a few renames, so they happen all or not at all.

    Their Python handlers are swapped for one that notes the signal, and the first noted one
    is passed to its own handler on leaving. (Blocking them with pthread_sigmask holds them in
    this thread only: the kernel then hands a Ctrl-C to another thread, numba's workers, and
    Python runs the handler in the main thread all the same, between two renames.) Outside
    the main thread, where no signal handler runs, nothing is held.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: noted.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for s in noted[:1]:
            handler = previous[s]
            if callable(handler):
                handler(s, None)  # default_int_handler raises KeyboardInterrupt, and so on
            elif handler != signal.SIG_IGN:
                signal.raise_signal(s)  # the default action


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
        """Rename the staging folder into place, replacing `out` as a whole under `force`.

        The renames and the removal of the replaced folder happen with SIGINT and SIGTERM
        held (see `_signals_held`); one that arrived meanwhile is raised after them, with
        `published` True and `published_out` set on the exception.
        """
        old = self.out.parent / f".{self.out.name}.replaced-{os.getpid()}"
        try:
            with _signals_held():
                if self.out.is_symlink() or self.out.exists():
                    if self.out.is_dir() and not self.out.is_symlink() and not any(
                            self.out.iterdir()):
                        self.out.rmdir()
                    elif self.force and is_output_folder(self.out):
                        _remove(old)
                        os.rename(self.out, old)
                        try:
                            os.rename(self.path, self.out)
                        except OSError:
                            os.rename(old, self.out)
                            raise
                        self.published = True
                        _remove(old)
                        return
                    else:
                        self._kept = True
                        raise UserError(f"--out {self.out}: appeared while this command ran; "
                                        f"its results are in {self.path}")
                os.rename(self.path, self.out)
                self.published = True
        except BaseException as exc:
            if self.published:
                exc.published_out = self.out
            raise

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
