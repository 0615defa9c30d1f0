"""Tables 1-3 and the section 3.4 figure of the reference, recomputed from its own data.

Usage: ``python -m analysis.reproduce_paper [--json]``
"""

from __future__ import annotations

import argparse
import json

from orthoglide_pin.study.reproduction import section_3_4, table1, table2_and_3


def run(quiet: bool = True) -> dict:
    """Computed figures beside the printed ones (mm)."""
    result = {"table1": table1(), "table2_3": table2_and_3(), "section_3_4": section_3_4()}
    if not quiet:
        print_report(result)
    return result


def _row(label: str, values, width: int = 7) -> str:
    return f"{label:28}" + "".join(f"{v:{width}.2f}" for v in values)


def print_report(result: dict) -> None:
    print("Table 1: residual differences after fitting {drho} [mm] (computed / printed)")
    for e, t in result["table1"].items():
        print(_row(f"  exp. {e} computed", t["expected"]) + f"   rms {t['rms_expected']:.2f}")
        print(_row(f"  exp. {e} printed", t["printed_expected"]) + f"   rms {t['printed_rms_expected']:.2f}")
    print("\nTable 2: fitted readings J theta [mm] (computed / printed), rows " + " ".join(result["table2_3"][2]["rows"]))
    for e, t in result["table2_3"].items():
        for name, s in t["sets"].items():
            print(_row(f"  exp. {e} {{{name}}} computed", s["expected"]) + f"   rms after {s['rms_after']:.3f}")
            print(_row(f"  exp. {e} {{{name}}} printed", s["printed_expected"]) + f"   average   {s['printed_average']:.2f}")
    print("\nTable 3: estimates from experiment 2 [mm] (computed / printed)")
    for name, s in result["table2_3"][2]["sets"].items():
        print(_row(f"  {{{name}}} computed", s["estimate"]))
        print(_row(f"  {{{name}}} printed", s["printed_estimate"]))
    s = result["section_3_4"]
    print(
        f"\nSection 3.4: alpha = {s['alpha_1_deg']:.2f} / {s['alpha_2_deg']:.2f} deg (printed 11.0 / -18.7); "
        f"sigma = {s['sigma_mm']} mm gives std {s['rms_std_mm']:.3f} mm (printed about {s['printed_std_mm']} mm, "
        f"which sigma = {s['sigma_giving_printed_std_mm']:.4f} mm would give)"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object (lengths in mm)")
    args = parser.parse_args(argv)
    result = run(quiet=args.json)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
