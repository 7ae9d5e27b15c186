"""Where nonholo writes. Every writer (tables, figures, the GIF, the viewer, bags) goes through
here: it writes the files it names and replaces only those, and never deletes a file that it
did not write, a folder, or what a symbolic link points to."""

from __future__ import annotations

from pathlib import Path

from nonholo.errors import InvalidInputError

BAG_FILES = ("metadata.yaml", "*.mcap")
"""What a ROS 2 bag folder that nonholo writes holds (rosbags' MCAP storage)."""


def _named(path: str | Path, what: str, kind: str, *, here: bool = False) -> Path:
    """``path``, refused when empty, or (unless ``here``) when it is '.' or '..'."""
    text = str(path)
    if not text.strip() or (not here and (Path(text) in (Path("."), Path("..")) or text.endswith(("/.", "/..")))):
        raise InvalidInputError(f"{what}={text!r} must name a {kind}{'' if here else ' of its own'}")
    return Path(text)


def output_file(path: str | Path, *, what: str = "path") -> Path:
    """``path`` as a file to write: refused when empty, a folder or a symbolic link (which
    would write where it points)."""
    out = _named(path, what, "file")
    if out.is_symlink():
        raise InvalidInputError(f"{what}='{out}' is a symbolic link: give the file itself")
    if out.is_dir():
        raise InvalidInputError(f"{what}='{out}' is a folder: give a file's path")
    return out


def output_folder(path: str | Path, *, what: str = "out") -> Path:
    """``path`` as a folder to write files into (the working folder too: only the writer's
    own files are replaced), made if need be: refused when empty or an existing file."""
    out = _named(path, what, "folder", here=True)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{what}='{out}' is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def bag_folder(path: str | Path, *, overwrite: bool) -> Path:
    """``path`` as a ROS 2 bag's folder, which must not exist when written. An earlier bag
    there is replaced with ``overwrite=True``, file by file by name (``metadata.yaml``,
    ``*.mcap``); a folder holding anything else, a symbolic link or a file is refused."""
    out = _named(path, "path", "folder")
    if out.is_symlink():
        raise InvalidInputError(f"path='{out}' is a symbolic link: give the bag's folder itself")
    if not out.exists():
        return out
    if not out.is_dir():
        raise InvalidInputError(f"path='{out}' is a file, not a bag's folder")
    if not overwrite:
        raise FileExistsError(f"{out} exists (overwrite=True replaces the bag there)")
    ours = {p for pattern in BAG_FILES for p in out.glob(pattern) if p.is_file() and not p.is_symlink()}
    foreign = sorted(p.name for p in out.iterdir() if p not in ours)
    if foreign:
        raise InvalidInputError(f"path='{out}' holds files that are not a bag's ({', '.join(foreign[:5])}"
                                f"{', ...' if len(foreign) > 5 else ''}): nonholo replaces only a bag it wrote; "
                                "give another folder")
    for p in ours:
        p.unlink()
    out.rmdir()
    return out


__all__ = ["bag_folder", "output_file", "output_folder"]
