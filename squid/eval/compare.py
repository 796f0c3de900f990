"""Student against its teachers: per tunnel class and band, the student's success next to its class's expert.

Reads the results.csv of an evaluation (one folder, or a merged one) that holds the student and the experts,
and prints the markdown table docs/TRAINING.md records (the paper's claim: one student that matches each
class's specialist). A teacher is named by its policy label; by default the label of each class's expert is
the class name (``--policies circle=logs/squid_circle/<run> ...``).

    python -m squid.eval.compare docs/results/<name> --student student [--teachers circle=circle ...]
"""

from __future__ import annotations

import argparse
import csv
import os

from squid.tunnels import BANDS, TUNNEL_CLASSES


def read_results(folder: str) -> dict[tuple[str, str, str], dict]:
    """Return (policy, class, band) -> row of ``folder``/results.csv (success counts as ints)."""
    path = os.path.join(folder, "results.csv")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"no results.csv in {folder}: give an evaluation folder (docs/results/<name>)")
    with open(path, newline="") as f:
        return {(r["policy"], r["tunnel_class"], r["band"]): r for r in csv.DictReader(f)}


def compare(rows: dict, student: str, teachers: dict[str, str]) -> list[dict]:
    """Return one dict per (class, band) where both the student and that class's teacher were evaluated."""
    policies = {p for p, _, _ in rows}
    missing = [p for p in [student, *teachers.values()] if p not in policies]
    if missing:
        raise ValueError(f"policies {missing} are not in the results; evaluated: {sorted(policies)}")
    out = []
    for cls in TUNNEL_CLASSES:
        for band in [*BANDS, "all"]:
            if cls not in teachers:
                continue
            keys = [(cls, b) for b in (BANDS if band == "all" else [band])]
            s = [rows.get((student, c, b)) for c, b in keys]
            t = [rows.get((teachers[cls], c, b)) for c, b in keys]
            if any(r is None for r in s + t):
                continue
            ks, ns = sum(int(r["success_count"]) for r in s), sum(int(r["trials"]) for r in s)
            kt, nt = sum(int(r["success_count"]) for r in t), sum(int(r["trials"]) for r in t)
            out.append({"tunnel_class": cls, "band": band, "teacher": teachers[cls], "teacher_success": (kt, nt),
                        "student_success": (ks, ns), "ratio": (ks / ns) / (kt / nt) if kt else float("nan")})
    return out


def markdown(table: list[dict]) -> str:
    """Render ``compare``'s rows as the markdown table of docs/TRAINING.md."""
    lines = ["| class | band | teacher | teacher success | student success | student / teacher |",
             "|---|---|---|---:|---:|---:|"]
    for r in table:
        (kt, nt), (ks, ns) = r["teacher_success"], r["student_success"]
        ratio = "-" if r["ratio"] != r["ratio"] else f"{r['ratio']:.2f}"
        band = f"**{r['band']}**" if r["band"] == "all" else r["band"]
        lines.append(f"| {r['tunnel_class']} | {band} | {r['teacher']} | {kt}/{nt} ({100 * kt / nt:.0f} %) "
                     f"| {ks}/{ns} ({100 * ks / ns:.0f} %) | {ratio} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", help="evaluation folder holding results.csv")
    p.add_argument("--student", default="student", help="the student's policy label")
    p.add_argument("--teachers", nargs="*", default=[], metavar="CLASS=LABEL",
                   help="teacher label per class (default: the class name for every class)")
    a = p.parse_args(argv)
    rows = read_results(a.folder)
    evaluated = {pol for pol, _, _ in rows}
    teachers = {c: c for c in TUNNEL_CLASSES if c in evaluated}  # default: the classes whose expert was evaluated
    for item in a.teachers:
        cls, sep, label = item.partition("=")
        if not sep or cls not in TUNNEL_CLASSES:
            p.error(f"--teachers takes CLASS=LABEL with CLASS one of {', '.join(TUNNEL_CLASSES)}, got '{item}'")
        teachers[cls] = label
    print(markdown(compare(rows, a.student, teachers)))


if __name__ == "__main__":
    main()
