"""``index.html``: the page of an output folder that ties its table, plots and replay together.

Every command that writes a folder (``run``, ``compare``, ``sweep``, ``tune``) writes one: the
text table, each PNG inline, the replay in a frame and links to the data files, all by
relative path, so the folder can be moved or served as it is. Nothing is fetched from the internet.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..plant.result import SimulationResult, atomic_write
from ..plant.run_info import ran_on

__all__ = ["engine_lines", "write_index"]

_STYLE = """body {font: 14px sans-serif; margin: 1.5em auto; max-width: 1100px; color: #222;}
pre {background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 12px;}
img {max-width: 100%; border: 1px solid #ddd; margin: 0.4em 0;}
iframe {width: 100%; height: 600px; border: 1px solid #ddd;}
.warning {color: #b00; font-weight: bold;}"""


def engine_lines(results: Mapping[str, SimulationResult]) -> list[str]:
    """One line per run saying what ran it: ``"variable: the compiled engine (python law)"``
    (the engine and, on the compiled engine, whether the law ran in C++ or in Python), with
    why ``engine="auto"`` fell back where it did."""
    lines = []
    for label, result in results.items():
        info = result.info
        note = f"; {info.engine_note}" if info.engine_note else ""
        engine = f"the {info.engine or 'unknown'} engine"
        lines.append(f"{label}: {ran_on(engine, info.engine_path)}{note}")
    return lines


def write_index(folder: str | Path, title: str, table: str, files: Sequence[Path],
                warnings: Sequence[str] = (), notes: Sequence[str] = ()) -> Path:
    """Write ``folder/index.html`` and return its path.

    Parameters
    ----------
    folder
        The output folder (the links are relative to it).
    title
        Page title and heading.
    table
        The command's text table (shown preformatted; empty: none).
    files
        Files written into ``folder``: PNGs are shown, ``replay.html`` is framed, the rest
        linked.
    warnings
        Lines shown in red above the table (a diverged run, for instance).
    notes
        Lines shown under the table (the engine of each run: :func:`engine_lines`).
    """
    folder = Path(folder)
    names = list(dict.fromkeys(Path(f).name for f in files if Path(f).name != "index.html"))
    parts = [f"<h1>{html.escape(title)}</h1>"]
    parts += [f'<p class="warning">{html.escape(line)}</p>' for line in warnings]
    if table:
        parts.append(f"<pre>{html.escape(table)}</pre>")
    parts += [f'<p class="note">{html.escape(line)}</p>' for line in notes]
    pictures = [n for n in names if n.endswith(".png")]
    if "replay.html" in names:
        parts.append('<h2>Replay</h2><iframe src="replay.html" title="replay"></iframe>'
                     '<p><a href="replay.html">replay.html</a> (full window)</p>')
    if pictures:
        parts.append("<h2>Plots</h2>")
        parts += [f'<figure><img src="{html.escape(n)}" alt="{html.escape(n)}">'
                  f"<figcaption>{html.escape(n)}</figcaption></figure>" for n in pictures]
    data = [n for n in names if n not in pictures and n != "replay.html"]
    if data:
        parts.append("<h2>Data</h2><ul>" + "".join(
            f'<li><a href="{html.escape(n)}">{html.escape(n)}</a></li>' for n in data) + "</ul>")
    page = (f'<!DOCTYPE html>\n<html>\n<head><meta charset="utf-8"><title>{html.escape(title)}'
            f"</title>\n<style>\n{_STYLE}\n</style></head>\n<body>\n" + "\n".join(parts)
            + "\n</body>\n</html>\n")
    path = folder / "index.html"
    with atomic_write(path) as handle:
        handle.write(page.encode("utf-8"))
    return path
