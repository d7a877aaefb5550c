"""Write dm_control's swimmer at 6 and 12 links and import them with the automatic partition:
robots/imported/swimmer-6 and swimmer-12 (robot.xml, scene.xml, partition.json/.yaml).

    .venv/bin/python robots/imported/make_swimmers.py

The models are dm_control's own generator (`dm_control.suite.swimmer.get_model_and_assets(n)`,
in the installed package), not ours; `--forward -y` because the swimmer's nose points along
its head's -y. Re-running it rewrites both folders from the installed dm_control.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from dm_control.suite import swimmer

from morphogen.importer import import_robot, write_imported

HERE = Path(__file__).resolve().parent
LINKS = (6, 12)


def write_swimmer_source(n_links: int, folder: Path) -> Path:
    """dm_control's n-link swimmer and the files it includes, as they ship (the model named
    swimmer-<n>, so the two imports have their own names)."""
    xml, assets = swimmer.get_model_and_assets(n_links)
    for name, data in assets.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    source = folder / f"swimmer-{n_links}.xml"
    source.write_bytes(
        xml.replace(b'<mujoco model="swimmer">', f'<mujoco model="swimmer-{n_links}">'.encode(), 1)
    )
    return source


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for n in LINKS:
            imported = import_robot(write_swimmer_source(n, Path(tmp)), forward="-y")
            out = HERE / f"swimmer-{n}"
            write_imported(imported, out)
            print(f"swimmer-{n}: {len(imported.partition.modules)} modules -> {out}")


if __name__ == "__main__":
    main()
