"""DIR/report.html: the campaign report as one self-contained page.

Everything is inside the file: inline CSS, the figures as base64 PNG data URIs, no scripts and
nothing fetched from a network, so the page opens offline and can be mailed. The only links
are relative ones to the run directories (``runs/<run-id>/``) and their ``replay.html``, which
work while the page sits in DIR.
"""

from __future__ import annotations

import base64
import re
from collections.abc import Sequence
from html import escape
from urllib.parse import quote

from ffplan.campaign.report import overview
from ffplan.campaign.report_figures import FigureSet
from ffplan.campaign.results import RunRecord
from ffplan.campaign.spec import CampaignSpec
from ffplan.campaign.store import CampaignStore
from ffplan.campaign.tables import Table, paper_tables, runs_table

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.5em auto;
       max-width: 1250px; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; margin-top: 1.8em; border-bottom: 1px solid #ccc; }
nav a { margin-right: 1em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; }
th { background: #eef2f7; text-align: left; }
td:not(:first-child) { text-align: right; font-variant-numeric: tabular-nums; }
tr:nth-child(even) td { background: #fafafa; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption, .note { color: #555; font-size: 0.9em; }
code { background: #f3f3f3; padding: 0 0.2em; }
"""


class Html(str):
    """Text that is already HTML (not escaped again in a table cell)."""


def _cell(text: str, tag: str) -> str:
    return f"<{tag}>{text if isinstance(text, Html) else escape(text)}</{tag}>"


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")


def _code(text: str) -> str:
    """Escaped text with Markdown's `code` spans as <code>."""
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", escape(text))


def _heading(title: str) -> str:
    return f'<h2 id="{_anchor(title)}">{escape(title)}</h2>'


def table_html(table: Table, heading: bool = True) -> str:
    """A ``Table`` as HTML: its heading (unless ``heading`` is False), the table, its note."""
    head = "".join(_cell(h, "th") for h in table.header)
    body = "\n".join("<tr>" + "".join(_cell(c, "td") for c in row) + "</tr>"
                     for row in table.rows)
    note = f'<p class="note">{_code(table.note)}</p>' if table.note else ""
    return ((_heading(table.title) + "\n" if heading else "")
            + f"<table><thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody></table>{note}")


def _run_href(run_id: str, name: str = "") -> str:
    return f"runs/{quote(run_id)}/{name}"


def _figures_html(fs: FigureSet) -> str:
    runs = ""
    if fs.runs:
        runs = " Runs: " + ", ".join(f'<a href="{_run_href(r)}">{escape(r)}</a>'
                                     for r in fs.runs) + "."
    parts = [_heading(fs.title), f'<p class="note">{_code(fs.note)}{runs}</p>']
    if fs.table is not None:
        parts.append(table_html(fs.table, heading=False))
    for path in fs.paths:
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        parts.append(f'<figure><img src="data:image/png;base64,{data}" alt="{escape(path.stem)}">'
                     f"<figcaption>{escape(path.name)}</figcaption></figure>")
    return "\n".join(parts)


def _runs_html(store: CampaignStore, records: Sequence[RunRecord]) -> str:
    """The list of runs with a link to each run directory and its replay."""
    table = runs_table(records)
    rows = []
    for rec, row in zip(records, table.rows, strict=True):
        rid = rec.spec.run_id
        replay = (Html(f'<a href="{_run_href(rid, "replay.html")}">replay</a>')
                  if (store.run_dir(rid) / "replay.html").is_file() else "–")
        rows.append([Html(f'<a href="{_run_href(rid)}">{escape(rid)}</a>'), *row[1:], replay])
    return table_html(Table(table.title, [*table.header, "Replay"], rows,
                            "Run ids link to the run directories (summary.json, trajectory.csv); "
                            "`ffplan replay runs/<run-id> --html` writes a replay."))


def render_html(spec: CampaignSpec, store: CampaignStore, records: Sequence[RunRecord],
                errors: dict[str, str], figures: Sequence[FigureSet]) -> str:
    """report.html as text.

    Args:
        spec: the campaign.
        store: its directory (run directories, figures).
        records: the finished runs.
        errors: run id → message of runs that failed.
        figures: the figure sections written by ``write_report_figures``.
    """
    tables = paper_tables(spec, records)
    sections = [table_html(t) for t in tables] + [_figures_html(fs) for fs in figures]
    sections.append(_runs_html(store, records))
    if errors:
        items = "\n".join(f"<li><code>{escape(rid)}</code>: {escape(msg.splitlines()[0])}</li>"
                          for rid, msg in errors.items())
        sections.append(f"{_heading('Failed runs (retried on the next start)')}\n<ul>{items}</ul>")
    titles = [t.title for t in tables] + [fs.title for fs in figures] + ["All runs"]
    nav = " ".join(f'<a href="#{_anchor(t)}">{escape(t.split(" — ")[0])}</a>' for t in titles)
    intro = _code(overview(spec, records, errors))
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>Campaign {escape(spec.name)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>Campaign {escape(spec.name)}</h1>",
        f"<p>{intro}</p>",
        f"<nav>{nav}</nav>",
        *sections,
        "</body></html>",
    ]) + "\n"
