"""Printable worksheets: the Markdown sheets in ``worksheets/`` as PDFs.

Markdown is turned into a plain, print-friendly HTML page (mistune, which nbconvert already
brings) and printed to PDF by headless Chromium (``--print-to-pdf``), so no LaTeX is needed.
"""

from __future__ import annotations

import html
import subprocess
import tempfile
from pathlib import Path

STYLE = """
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 11pt; line-height: 1.45; margin: 0 1.5cm; }
h1 { font-size: 17pt; border-bottom: 1px solid #444; padding-bottom: 4pt; }
h2 { font-size: 13pt; margin-top: 16pt; }
table { border-collapse: collapse; width: 100%; margin: 8pt 0; }
th, td { border: 1px solid #888; padding: 4pt 6pt; text-align: left; vertical-align: top; }
th { background: #eee; }
code { font-family: "DejaVu Sans Mono", monospace; font-size: 10pt; }
li { margin: 3pt 0; }
@page { size: A4; margin: 1.5cm 0; }
"""


def worksheets_dir() -> Path:
    """The course's worksheets/ folder (next to the package in a source checkout)."""
    here = Path(__file__).resolve().parents[2] / "worksheets"
    if not here.is_dir():
        raise FileNotFoundError(f"no worksheets/ folder at {here}: run from a source checkout of realant_edu")
    return here


def to_html(markdown: str, title: str) -> str:
    """A standalone HTML page of one worksheet; checkboxes '[ ]' print as empty boxes."""
    import mistune

    body = mistune.html(markdown).replace("[ ]", "&#9744;")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{STYLE}</style></head><body>{body}</body></html>")


def build_pdfs(out_dir: Path, folder: Path | None = None, names: list[str] | None = None,
               timeout: float = 120.0) -> list[Path]:
    """Write one PDF per worksheet (all, or those whose file stem is in ``names``) to ``out_dir``."""
    from realant_edu.viz.browser import chromium_flags, find_chromium

    exe = find_chromium()
    if exe is None:
        raise RuntimeError("no chromium on PATH: install Debian's `chromium` (apt-get install -y chromium) "
                           "to print the worksheets, or print the Markdown files from any viewer")
    folder = Path(folder) if folder is not None else worksheets_dir()
    sheets = sorted(p for p in folder.glob("*.md") if p.stem != "README" and (not names or p.stem in names))
    if names:
        missing = sorted(set(names) - {p.stem for p in sheets})
        if missing:
            raise FileNotFoundError(f"no worksheets {missing} in {folder}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with tempfile.TemporaryDirectory(prefix="realant-worksheets-") as tmp:
        for sheet in sheets:
            page = Path(tmp) / f"{sheet.stem}.html"
            page.write_text(to_html(sheet.read_text(), sheet.stem), encoding="utf-8")
            pdf = out_dir / f"{sheet.stem}.pdf"
            pdf.unlink(missing_ok=True)
            cmd = [exe, *chromium_flags(str(Path(tmp) / "profile")), "--no-pdf-header-footer",
                   f"--print-to-pdf={pdf}", page.as_uri()]
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
            if not pdf.exists():
                raise RuntimeError(f"chromium wrote no PDF for {sheet.name} (exit {proc.returncode}): "
                                   f"{proc.stderr[-1500:]}")
            written.append(pdf)
    return written
