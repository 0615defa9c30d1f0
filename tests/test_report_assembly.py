"""The report's assembly: numbering, timing, report.json keys, and the Markdown -> HTML renderer."""

from html.parser import HTMLParser

import pytest

from orthoglide_pin import PROTOTYPE
from orthoglide_pin.report import markdown as md
from orthoglide_pin.report.report import SECTIONS, build_sections, report_data, report_markdown, section_name
from orthoglide_pin.report.section import ReportContext, Section
from orthoglide_pin.report.settings import QUICK


class _Text(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.text, self.tags = [], []

    def handle_data(self, data: str) -> None:
        self.text.append(data)

    def handle_starttag(self, tag, attrs) -> None:
        self.tags.append((tag, dict(attrs)))


def _parse(html: str) -> _Text:
    parser = _Text()
    parser.feed(html)
    return parser


def _first(context, settings):
    return Section("First", "text one", {"first_mm": 1.0}, seconds=-1.0)


def _left_out(context, settings):
    return None


def _second(context, settings):
    return Section("Second", "text two", {"second_mm": 2.0})


def _clashing(context, settings):
    return Section("Clash", "", {"first_mm": 3.0})


@pytest.fixture
def context(tmp_path):
    return ReportContext(geometry=PROTOTYPE, sigma_mm=0.01, folder=tmp_path, geometry_source="my_*file*.yaml <b>")


def test_sections_are_numbered_in_order_timed_and_left_out_ones_skipped(context, capsys):
    done = build_sections(context, QUICK, (_first, _left_out, _second))
    assert [s.title for _, s in done] == ["First", "Second"]
    assert all(s.seconds >= 0.0 and s.cpu_seconds >= 0.0 for _, s in done)  # the report's own timing, not the section's -1
    text = report_markdown(context, done)
    assert "## 1. First\n\ntext one" in text and "## 2. Second\n\ntext two" in text
    data = report_data(context, done)
    assert data["first_mm"] == 1.0 and data["second_mm"] == 2.0 and data["sigma_mm"] == 0.01
    assert [s["title"] for s in data["sections"]] == ["First", "Second"]
    assert [s["seconds"] for s in data["sections"]] == [s.seconds for _, s in done]
    assert [s["cpu_seconds"] for s in data["sections"]] == [s.cpu_seconds for _, s in done]
    err = capsys.readouterr().err
    assert "[1/4]" in err and "[3/4]" in err and "left out" in err


def test_two_sections_writing_one_key_is_an_error(context):
    done = build_sections(context, QUICK, (_first, _clashing))
    with pytest.raises(ValueError, match="first_mm"):
        report_data(context, done)


def test_every_section_has_its_own_module_and_name():
    names = [section_name(f) for f in SECTIONS]
    assert len(set(names)) == len(names)
    assert all(f.__module__ == f"orthoglide_pin.report.sections.{n}" for f, n in zip(SECTIONS, names))


def test_html_is_the_markdown_rendered_tables_images_code_and_escaped_text(context):
    source = md.join(
        md.text("a_b *c* <script>x</script> [l](u) &copy; | #"),
        md.table(["name", "value [mm]"], [["x|y", 0.123456], ["z", float("nan")]]),
        md.image("f.png", "A caption"),
        md.code("key: <1>\n```inner```"),
    )
    page = _parse(md.to_html(source, "T"))
    tags = [t for t, _ in page.tags]
    assert "script" not in tags and "em" in tags  # the caption is emphasised, the text's *c* is not
    words = "".join(page.text)
    assert "a_b *c* <script>x</script> [l](u) &copy; | #" in words
    cells = [t for t in page.text if t.strip()]
    assert cells[cells.index("name") : cells.index("name") + 6] == ["name", "value [mm]", "x|y", "0.1235", "z", "-"]
    assert ("img", {"src": "f.png", "alt": "A caption"}) in page.tags
    assert "key: <1>\n```inner```\n" in page.text


def test_a_geometry_file_name_shows_as_written(context):
    page = _parse(md.to_html(report_markdown(context, []), "T"))
    assert "Geometry: my_*file*.yaml <b>." in "".join(page.text)
    assert "b" not in [t for t, _ in page.tags]


def test_the_context_builds_one_machine_for_all_sections(context):
    assert "machine" not in vars(context)  # nothing built until a section asks
    machine = context.machine
    assert context.machine is machine and machine.geometry == context.geometry


def test_every_section_has_a_test_of_its_own():
    """A section in SECTIONS is called on its own somewhere in tests/ (issue 10: each on a small case)."""
    from pathlib import Path

    tests = "\n".join(p.read_text(encoding="utf-8") for p in Path(__file__).parent.glob("test_*.py"))
    untested = [
        name
        for name in map(section_name, SECTIONS)
        if f"{name}.section(" not in tests and f"orthoglide_pin.report.sections.{name} import section" not in tests
    ]
    assert untested == [], f"report sections without a test of their own: {untested}"
