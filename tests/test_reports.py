"""reports: the crosstalk report of seed_baseline against seed_rc_filter, as HTML and as PDF.

One report is built for the module (with the time-domain runs, ~20 s); the tests read it.  The PDF
checks use poppler's ``pdftoppm`` and ``pdftotext`` (Debian ``poppler-utils``, installed by
``.ci/run``).
"""

from __future__ import annotations

import base64
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from linhydro.errors import LabError
from linhydro.lab import load_lab
from reports import FILE_NAMES, SECTION_TITLES, build_report, section_titles

MIN_PAGES = 10          # the report of two labs runs to about 20 A4 pages
MIN_PAGE_BYTES = 2000   # a page rendered at 40 dpi with any text or figure on it is larger


class _Doc(HTMLParser):
    """Collects what the tests look at: headings, images, tables, links, unclosed elements."""

    VOID = {"meta", "img", "br", "hr", "link", "input", "col", "source", "wbr"}

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.headings: list[tuple[str, str]] = []
        self.images: list[dict[str, str | None]] = []
        self.urls: list[tuple[str, str]] = []
        self.tables: list[dict[str, object]] = []
        self.tags: set[str] = set()
        self._text: list[str] | None = None
        self._table: dict[str, object] | None = None
        self._row: list[str] | None = None
        self._section = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.add(tag)
        a = dict(attrs)
        for key in ("src", "href", "action", "data", "poster", "srcset"):
            if key in a:
                self.urls.append((tag, str(a[key])))
        if "style" in a and "url(" in str(a["style"]):
            self.urls.append((tag, str(a["style"])))
        if tag == "img":
            self.images.append(a)
        if tag in ("h1", "h2", "h3"):
            self._text = []
        if tag == "table":
            self._table = {"header": [], "rows": [], "caption": "", "section": self._section}
        if tag == "tr" and self._table is not None:
            self._row = []
        if tag in ("td", "th"):
            self._text = []
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
        else:
            self.stack.pop()
        text = " ".join("".join(self._text or []).split())
        if tag in ("h1", "h2", "h3"):
            self.headings.append((tag, text))
            if tag == "h2":
                self._section = text
            self._text = None
        if tag in ("td", "th") and self._row is not None:
            self._row.append(text)
            self._text = None
        if tag == "tr" and self._table is not None and self._row is not None:
            key = "header" if "thead" in self.stack else "rows"
            if key == "header":
                self._table["header"] = self._row
            else:
                self._table["rows"].append(self._row)  # type: ignore[union-attr]
            self._row = None
        if tag == "table" and self._table is not None:
            self.tables.append(self._table)
            self._table = None

    def handle_data(self, data: str) -> None:
        if self._text is not None:
            self._text.append(data)


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    base, rc = load_lab("seed_baseline"), load_lab("seed_rc_filter")
    out = tmp_path_factory.mktemp("report") / "seed_baseline"   # does not exist yet: created
    files = build_report(base, [rc], out)
    return {"base": base, "designs": [rc], "out": out, "files": files}


@pytest.fixture(scope="module")
def html_text(built: dict[str, object]) -> str:
    return built["files"]["html"].read_text(encoding="utf-8")  # type: ignore[index]


@pytest.fixture(scope="module")
def doc(html_text: str) -> _Doc:
    d = _Doc()
    d.feed(html_text)
    d.close()
    return d


# ---- the files -------------------------------------------------------------------------------
def test_writes_both_files_in_a_new_directory(built: dict[str, object]) -> None:
    files, out = built["files"], built["out"]
    assert set(files) == {"html", "pdf"}  # type: ignore[arg-type]
    for fmt, path in files.items():  # type: ignore[union-attr]
        assert path == out / FILE_NAMES[fmt]
        assert path.is_file() and path.stat().st_size > 10_000
    assert not list(out.glob("*.part"))  # type: ignore[union-attr]


def test_refuses_to_overwrite(built: dict[str, object]) -> None:
    files = built["files"]
    before = {k: p.stat().st_mtime_ns for k, p in files.items()}  # type: ignore[union-attr]
    with pytest.raises(LabError, match="refusing to overwrite"):
        build_report(built["base"], built["designs"], built["out"])  # type: ignore[arg-type]
    with pytest.raises(LabError, match="report.pdf"):
        build_report(built["base"], [], built["out"], formats=("pdf",), run_nonlinear=False)  # type: ignore[arg-type]
    assert {k: p.stat().st_mtime_ns for k, p in files.items()} == before  # type: ignore[union-attr]


def test_overwrite_true_replaces_and_says_what_was_not_run(built: dict[str, object], tmp_path: Path) -> None:
    shutil.copy(built["files"]["html"], tmp_path / "report.html")  # type: ignore[index]
    files = build_report(built["base"], [], tmp_path, formats=("html",), overwrite=True,  # type: ignore[arg-type]
                         run_nonlinear=False)
    assert set(files) == {"html"} and not (tmp_path / "report.pdf").exists()
    text = files["html"].read_text(encoding="utf-8")
    assert "run_nonlinear=False" in text
    d = _Doc()
    d.feed(text)
    h2 = [t for tag, t in d.headings if tag == "h2"]
    assert len(h2) == len(section_titles(built["base"]))  # type: ignore[arg-type]


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    lab = load_lab("seed_baseline")
    with pytest.raises(LabError, match="not a report format"):
        build_report(lab, [], tmp_path, formats=("docx",))
    with pytest.raises(LabError, match="empty"):
        build_report(lab, [], tmp_path, formats=())
    with pytest.raises(LabError, match="expected a Lab"):
        build_report(lab, ["seed_rc_filter"], tmp_path)  # type: ignore[list-item]
    not_a_dir = tmp_path / "file"
    not_a_dir.write_text("x")
    with pytest.raises(LabError, match="not a directory"):
        build_report(lab, [], not_a_dir)
    assert list(tmp_path.iterdir()) == [not_a_dir]


# ---- the HTML --------------------------------------------------------------------------------
def test_html_parses_with_balanced_elements(doc: _Doc) -> None:
    assert doc.errors == []
    assert doc.stack == []
    assert {"html", "head", "body", "style", "section", "table", "figure"} <= doc.tags


def test_html_has_every_section_heading(built: dict[str, object], doc: _Doc) -> None:
    titles = section_titles(built["base"], built["designs"])  # type: ignore[arg-type]
    assert titles == list(SECTION_TITLES.values())   # the seed baseline has choices, a design, the audit
    h2 = [t for tag, t in doc.headings if tag == "h2"]
    assert h2 == [f"{i}. {t}" for i, t in enumerate(titles, start=1)]
    h1 = [t for tag, t in doc.headings if tag == "h1"]
    assert h1 == ["Seed baseline (thesis section 2.2.2.6)"]


def test_html_is_self_contained(doc: _Doc, html_text: str) -> None:
    assert doc.images, "the report has figures"
    for img in doc.images:
        src = str(img.get("src"))
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
        assert img.get("alt")
    for tag, url in doc.urls:
        assert tag in ("img", "a"), f"<{tag}> refers to {url}"
        assert url.startswith(("data:", "#")), f"<{tag}> refers to {url}"
    assert not {"link", "script", "iframe", "object", "embed"} & doc.tags
    low = html_text.lower()
    for needle in ("http://", "https://", "url(", "@import", "file:"):
        assert needle not in low, needle


def test_html_figures_cover_bode_and_traces(doc: _Doc) -> None:
    alts = [str(i.get("alt")) for i in doc.images]
    for case in ("seed_baseline", "seed_rc_filter"):
        assert f"Bode plot of lf1.demand to lf2.pressure for {case}" in alts
    assert "Time traces of seed_baseline against seed_rc_filter" in alts


def test_every_table_has_rows(doc: _Doc) -> None:
    assert len(doc.tables) >= 12
    for t in doc.tables:
        header, rows = t["header"], t["rows"]
        assert header, f"table in {t['section']} has no header"
        assert rows, f"table in {t['section']} has no rows"
        for r in rows:  # type: ignore[union-attr]
            assert len(r) == len(header), f"table in {t['section']}: row {r} vs header {header}"


def _table(doc: _Doc, section: str, first_header: str) -> dict[str, object]:
    for t in doc.tables:
        if section in str(t["section"]) and t["header"][0] == first_header:  # type: ignore[index]
            return t
    raise AssertionError(f"no table starting {first_header!r} in {section!r}")


def test_seed_values_stand_beside_ours(doc: _Doc) -> None:
    t = _table(doc, "Tables 3.1-3.2", "case")
    kinds = [(r[0], r[1]) for r in t["rows"]]  # type: ignore[union-attr]
    assert kinds == [("seed_baseline", "ours"), ("", "seed"), ("seed_rc_filter", "ours"), ("", "seed")]
    seed_rc = t["rows"][3]  # type: ignore[index]
    assert "(1 psi)" in seed_rc[2] and "(3015 psi)" in seed_rc[3] and seed_rc[-1] == "$2,400"


def test_parameters_in_si_and_us(doc: _Doc) -> None:
    t = _table(doc, "Lab parameters", "component")
    rows = {r[1]: r for r in t["rows"] if r[1] in ("set_pressure", "max_flow")}  # type: ignore[union-attr]
    assert rows["set_pressure"][3:] == ["20.68 MPa", "3000 psi"]
    assert rows["max_flow"][4] == "30 gpm"


def test_cost_and_filters(doc: _Doc) -> None:
    cost = _table(doc, "Cost comparison", "design")
    assert cost["rows"][0] == ["seed_rc_filter", "$2,400", "$2,400"]  # type: ignore[index]
    t33 = _table(doc, "Table 3.3", "case")
    rc = [r for r in t33["rows"] if r[0] == "seed_rc_filter"]  # type: ignore[union-attr]
    assert rc and rc[0][1].startswith("lf1") and rc[0][4] == "4" and rc[0][5] == "7.81e+09" and rc[0][9] == "13"


# ---- the PDF ---------------------------------------------------------------------------------
def test_pdf_renders_page_by_page(built: dict[str, object], tmp_path: Path, poppler) -> None:
    exe = poppler("pdftoppm")
    pdf = built["files"]["pdf"]  # type: ignore[index]
    subprocess.run([exe, "-r", "40", "-png", str(pdf), str(tmp_path / "page")], check=True, timeout=120)
    pages = sorted(tmp_path.glob("page-*.png"))
    assert len(pages) >= MIN_PAGES
    sizes = [p.stat().st_size for p in pages]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pages)
    assert all(s > MIN_PAGE_BYTES for s in sizes), sizes


def test_pdf_text_has_every_section_heading(built: dict[str, object], poppler) -> None:
    exe = poppler("pdftotext")
    pdf = built["files"]["pdf"]  # type: ignore[index]
    text = subprocess.run([exe, "-layout", str(pdf), "-"], check=True, capture_output=True, text=True,
                          timeout=120).stdout
    flat = " ".join(text.split())
    for i, title in enumerate(section_titles(built["base"], built["designs"]), start=1):  # type: ignore[arg-type]
        assert f"{i}. {title}" in flat, title
    assert "Seed baseline (thesis section 2.2.2.6)" in flat
