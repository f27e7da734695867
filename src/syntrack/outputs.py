"""Output folders that are never stale, partial or silently overwritten, and `--force` that
deletes nothing but syntrack's own files.

A command checks its `--out` before any work (`check_out`), writes everything into a staging
folder beside it (`.NAME.partial-PID`, same parent so the final rename stays on one file system,
a name that does not look like a result) and renames that into place only when it is complete
(`StagedFolder.publish`). A command that fails or is interrupted removes its staging folder, so
`--out` is either absent, untouched (what was there before) or complete.

Every output folder holds `manifest.json` at its top (`MANIFEST`), written by `publish` into the
staging folder just before the rename, so it is never stale: the syntrack version and command
that wrote the folder, when (UTC), and every file in it (relative path and size in bytes).
A file syntrack adds later into an output folder (`syntrack animate`'s movie) is added to the
manifest with `adopt`. An existing non-empty `--out` is refused unless `force`, which replaces
it as a whole (no file of an earlier run survives), and only if its manifest is valid and it
holds nothing the manifest does not list (`replace_refusal`): `--force` never deletes a file
it did not write. A folder without a manifest but with `scenario.toml` at its top (an output of
a syntrack before manifests) is refused with the command that removes it by hand.

A SIGINT or SIGTERM that arrives while `publish` renames is held until the renames and the
removal of the replaced folder are done, then raised; the exception then carries
`published_out` (the complete `--out`), so that a caller can say the results are in place
rather than "nothing was written".
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from pathlib import Path, PurePosixPath

from syntrack.errors import UserError
from syntrack.held_signals import signals_held

STAGING_MARK = ".partial-"
MANIFEST = "manifest.json"  # at the top of every output folder: what syntrack wrote there
MANIFEST_FORMAT = 1  # manifest["syntrack_output"]
OLD_OUTPUT_MARK = "scenario.toml"  # the top of an output folder written before manifests


def write_json_whole(path: Path, data) -> None:
    """Write data as JSON to path through a temporary name beside it, renamed into place, so
    that path is never a partial file."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(path)


def default_out(out: Path | None, name: str) -> Path:
    """--out, or runs/NAME when it is not given (`name`: a scenario name, a plain token by the
    scenario's rule, with a suffix such as -montecarlo)."""
    if out is not None:
        return out
    folder = Path("runs") / name
    if name in ("", ".", "..") or folder.parent != Path("runs"):
        raise ValueError(f"default_out: {name!r} is not a plain name")  # the schema refuses it
    return folder


def _entries(folder: Path, prefix: str = "") -> Iterator[tuple[str, os.DirEntry]]:
    """(relative POSIX path, entry) of everything under `folder`, sorted, a folder before what
    it holds; symbolic links are not followed."""
    for entry in sorted(os.scandir(folder), key=lambda e: e.name):
        yield f"{prefix}{entry.name}", entry
        if entry.is_dir(follow_symlinks=False):
            yield from _entries(Path(entry.path), f"{prefix}{entry.name}/")


def _files(folder: Path) -> list[dict]:
    """[{"path": relative POSIX path, "bytes": size}] of the plain files under `folder`, less
    MANIFEST at its top."""
    return [{"path": rel, "bytes": entry.stat(follow_symlinks=False).st_size}
            for rel, entry in _entries(folder)
            if rel != MANIFEST and entry.is_file(follow_symlinks=False)]


def _plain_relative(path) -> bool:
    """Whether `path` is a relative POSIX path inside its folder (no '..', '.' or '' parts)."""
    if not isinstance(path, str) or not path or path.startswith("/") or "\\" in path:
        return False
    return all(part not in ("", ".", "..") for part in path.split("/")) and path != MANIFEST


def _listed(folder: Path) -> set[str] | None:
    """The files folder/MANIFEST lists, or None when it is not a manifest syntrack wrote."""
    path = folder / MANIFEST
    if path.is_symlink() or not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(manifest, dict) or manifest.get("syntrack_output") != MANIFEST_FORMAT:
        return None
    files = manifest.get("files")
    if not isinstance(files, list) or not all(
            isinstance(f, dict) and _plain_relative(f.get("path")) for f in files):
        return None
    return {f["path"] for f in files}


def replace_refusal(folder: Path) -> str | None:
    """Why --force must not replace the non-empty folder `folder` (the rest of a one-line
    message that starts with it), or None when it may: a valid MANIFEST at its top, and nothing
    in it that the manifest does not list. A listed file that is missing is no reason."""
    listed = _listed(folder)
    if listed is None:
        if (folder / MANIFEST).is_file() or (folder / MANIFEST).is_symlink():
            return (f"its {MANIFEST} is not one syntrack wrote; --force only replaces a "
                    "syntrack output folder: choose another --out")
        if (folder / OLD_OUTPUT_MARK).is_file():  # name a file that is more telling first
            shown = sorted(os.listdir(folder), key=lambda name: name == OLD_OUTPUT_MARK)[0]
            return (f"holds {shown}, and no {MANIFEST} says that syntrack wrote it (an output "
                    "of an older syntrack, or files of yours); --force only replaces a folder "
                    "syntrack wrote: look inside, then remove it by hand (rm -r "
                    f"{shlex.quote(str(folder))}) or choose another --out")
        return (f"exists and is not a syntrack output folder (no {MANIFEST} in it); --force "
                "only replaces a syntrack output folder: choose another --out")
    folders = {str(p) for rel in listed for p in PurePosixPath(rel).parents if str(p) != "."}
    for rel, entry in _entries(folder):
        if entry.is_dir(follow_symlinks=False):
            ours = rel in folders  # a folder under a foreign one: that one came first
        else:
            # MANIFEST's own temporary name: what an interrupted `adopt` leaves
            ours = rel in (MANIFEST, MANIFEST + ".tmp") or (
                rel in listed and entry.is_file(follow_symlinks=False))
        if not ours:
            return (f"holds {rel}{'/' if entry.is_dir(follow_symlinks=False) else ''}, which "
                    f"syntrack did not write (not in its {MANIFEST}); --force only replaces "
                    "syntrack's own files: move it out or choose another --out")
    return None


def write_manifest(folder: Path, command: str | None) -> None:
    """Write MANIFEST into `folder`: the syntrack version and `command` that wrote it, when
    (UTC, ISO 8601) and every file in it (see `_files`)."""
    from syntrack import version

    write_json_whole(folder / MANIFEST, {
        "syntrack_output": MANIFEST_FORMAT, "syntrack_version": version(), "command": command,
        "written_at_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "files": _files(folder)})


def adopt(path: Path) -> Path | None:
    """Record the file `path`, which syntrack has written (or is about to write) inside an
    output folder, in that folder's manifest (the nearest folder above it with a valid one),
    with its size, 0 while it does not exist; the folder, or None when there is none. Call it
    before writing the file and again after, so that a file of syntrack's is never unlisted.
    """
    path = Path(os.path.abspath(path))
    for folder in path.parents:
        if _listed(folder) is not None:
            break
    else:
        return None
    manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    rel = path.relative_to(folder).as_posix()
    size = path.stat().st_size if path.is_file() and not path.is_symlink() else 0
    manifest["files"] = sorted([f for f in manifest["files"] if f["path"] != rel]
                               + [{"path": rel, "bytes": size}], key=lambda f: f["path"])
    write_json_whole(folder / MANIFEST, manifest)
    return folder


def check_out(out: Path, force: bool) -> Path:
    """Refuse `out` before any work if it cannot take this command's results.

    Refused: a file (or a file where a parent folder should be), a symbolic link, a folder
    that holds the current folder, a non-empty folder unless `force`, and under `force` a
    non-empty folder that `replace_refusal` refuses. Returns `out`.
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
        refusal = replace_refusal(out)
        if refusal is not None:
            raise UserError(f"--out {out}: {refusal}")
    return out


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink(missing_ok=True)
    elif path.exists():
        shutil.rmtree(path, ignore_errors=True)


class StagedFolder:
    """A staging folder for `out`: write into `.path`, then `publish()`, which adds MANIFEST
    naming `command` (the command line that writes the folder; None from Python).

    Use as a context manager: leaving it without `publish()` (an error, an interruption)
    removes the staging folder and any parent folders it had to create. `out` must have
    passed `check_out`. `also_replaces(out)`, if given, lets `force` replace a folder that
    `replace_refusal` refuses (a study of an older syntrack, resumed).
    """

    def __init__(self, out: Path, force: bool, command: str | None = None,
                 also_replaces: Callable[[Path], bool] | None = None):
        self.out = out
        self.force = force
        self.command = command
        self.also_replaces = also_replaces
        self._was_there = out.is_dir() and not out.is_symlink() and any(out.iterdir())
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
        """Write MANIFEST into the staging folder, then rename that into place, replacing `out`
        as a whole under `force` (if `replace_refusal` still allows it; else the results stay
        in the staging folder, and the UserError says where).

        The renames and the removal of the replaced folder happen with SIGINT and SIGTERM
        held (`held_signals.signals_held`); one that arrived meanwhile is raised after them,
        with `published` True and `published_out` set on the exception.
        """
        old = self.out.parent / f".{self.out.name}.replaced-{os.getpid()}"
        write_manifest(self.path, self.command)
        refusal = "is no longer a folder"
        try:
            with signals_held():
                if self.out.is_symlink() or self.out.exists():
                    if self.out.is_dir() and not self.out.is_symlink() and not any(
                            self.out.iterdir()):
                        self.out.rmdir()
                    elif self.force and self.out.is_dir() and not self.out.is_symlink() and (
                            (refusal := replace_refusal(self.out)) is None
                            or (self.also_replaces is not None
                                and self.also_replaces(self.out))):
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
                        if self.force and self._was_there:  # it changed meanwhile
                            raise UserError(f"--out {self.out}: {refusal}; this command's "
                                            f"results are in {self.path}")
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
