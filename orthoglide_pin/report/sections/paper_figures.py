"""Report section: the paper's printed figures beside the computed ones."""

from __future__ import annotations

from importlib import resources

from ...study.reproduction import section_3_4, table1, table2_and_3
from .. import markdown as md
from ..section import ReportContext, Section
from ..settings import ReportSettings

#: The notes on the reference, shipped as package data (``orthoglide_pin/data``; a test
#: keeps them equal to ``docs/paper-notes.md``) and copied into the report folder.
NOTES = "paper-notes.md"


def rows(t1: dict, t23: dict, s34: dict) -> list[list[str]]:
    """Table rows (figure, printed, computed, difference) from the reproduction results."""
    out = []
    for name in ("all", "rho", "L"):
        s = t23[2]["sets"][name]
        out.append(
            [
                f"Table 3 {{{name}}}",
                " ".join(f"{v:+.2f}" for v in s["printed_estimate"]),
                " ".join(f"{v:+.2f}" for v in s["estimate"]),
                f"{max(abs(a - b) for a, b in zip(s['estimate'], s['printed_estimate'])):.2f}",
            ]
        )
        out.append(
            [
                f"Table 2 exp. 2 average {{{name}}}",
                f"{s['printed_average']:.2f}",
                f"{s['rms_after']:.3f}",
                f"{abs(s['rms_after'] - s['printed_average']):.3f}",
            ]
        )
    for e in (1, 2, 3):
        t = t1[e]
        out.append(
            [
                f"Table 1 exp. {e} rms expected",
                f"{t['printed_rms_expected']:.2f}",
                f"{t['rms_expected']:.3f}",
                f"{abs(t['rms_expected'] - t['printed_rms_expected']):.3f}",
            ]
        )
    out.append(["section 3.4: alpha_1, alpha_2 [deg]", "11.0, -18.7", f"{s34['alpha_1_deg']:.2f}, {s34['alpha_2_deg']:.2f}", "-"])
    out.append(
        [
            f"section 3.4: std for sigma {s34['sigma_mm']} mm",
            f"{s34['printed_std_mm']}",
            f"{s34['rms_std_mm']:.3f}",
            f"printed value needs sigma = {s34['sigma_giving_printed_std_mm']:.4f} mm",
        ]
    )
    return out


def section(context: ReportContext, settings: ReportSettings) -> Section:
    """Tables 1-3 and section 3.4 of the paper, printed against computed (prototype data)."""
    t1, t23, s34 = table1(), table2_and_3(), section_3_4()
    text = md.join(
        md.table(("figure", "printed", "computed", "difference"), rows(t1, t23, s34)),
        "Table 2's expected-improvement columns are the fitted readings J theta (four entries carry a sign typo); "
        "the full-set estimates of "
        "Table 3 are ill-conditioned (the rounding of the readings to 0.01 mm allows 0.49 mm); Tables 1 and 2 disagree for experiment 3. "
        "The full list: [paper-notes.md](paper-notes.md) (copied into this report folder from the installed package).",
    )
    (context.folder / NOTES).write_text(
        resources.files("orthoglide_pin").joinpath("data", NOTES).read_text(encoding="utf-8"), encoding="utf-8"
    )
    data = {"paper": {"table1": t1, "table2_3": {str(k): v for k, v in t23.items()}, "section_3_4": s34}}
    where = (
        "the paper's prototype (L = 310.25 mm, actuator limits -100/+60 mm), whatever the report's geometry: "
        "the printed figures belong to it"
    )
    return Section("The paper's printed figures beside the computed ones", text, data, (NOTES,), geometry=where)
