"""The benchmark's table (thesis Table 3.1's analog) as Markdown, with the thesis's own figure beside the rows
it compares with. Names and failure texts come from files, so they are escaped as literal text."""
from __future__ import annotations

from lacectl.text import md_cell, md_text

THESIS_TABLE_3_1 = {"open-loop": 38, "closed-loop": 77}   # Drake, stage 1, the thesis's 100 conditions


def thesis_row(demo, res, stage) -> int | None:
    """The thesis's Table 3.1 figure beside a row, only where it compares: its demonstration's kind, stage 1,
    all 100 of the benchmark set (the thesis's own 100 conditions are not ours, but play the same role)."""
    builtin = demo.name in (f"{res.backend}-open-loop", f"{res.backend}-closed-loop")
    return THESIS_TABLE_3_1.get(demo.kind) if builtin and str(stage) == "1" and res.conditions == "benchmark" else None


def benchmark_table(rows, backend, stage, conditions) -> str:
    """The Markdown table of `rows`, (Results, thesis figure or None) pairs, run on `backend` at `stage` on
    the condition set `conditions`; where the episodes ran several stages, a column per stage and each policy's
    failures grouped by where they happened."""
    head = (f"Successes out of N (thesis Table 3.1 analog): backend {md_text(backend)}, "
            f"stage {md_text(stage)}, conditions {md_text(conditions)}\n\n")
    stages = sorted({s for res, _ in rows for e in res.episodes for s in e.success})
    per_stage = len(stages) > 1
    lines = ["| Parameterization | Policy | Successes |" + "".join(f" Stage {s} |" for s in stages if per_stage)
             + " Thesis (Drake) | Mean final cost | Largest grip force, joint excess | Episodes/s |"
             " Most common failure |",
             "|---|---|---|" + "---|" * (len(stages) if per_stage else 0) + "---|---|---|---|---|"]
    for res, thesis in rows:
        s = res.summary()
        fail = next(iter(s["failures"].items()), None)
        cost = "-" if s["mean_final_cost"] is None else f"{s['mean_final_cost']:.3g}"
        lines.append(f"| {md_cell(res.kind)} | {md_cell(res.policy)} | {res.successes()} / {res.n} |"
                     + "".join(f" {res.successes(st)} |" for st in stages if per_stage)
                     + f" {'-' if thesis is None else f'{thesis} / 100'} | {cost} | {_peaks(s)} | "
                     f"{s['episodes_per_s']:.2f} | "
                     f"{'-' if fail is None else md_cell(f'{fail[0]} ({fail[1]})')} |")
    if per_stage:      # where each policy's episodes failed, grouped by stage
        for res, _ in rows:
            lines.append(f"\n{md_text(res.policy)}, failures by where they happened (an episode can fail in several "
                         "places):")
            for where, reasons in res.failures_by_stage().items():
                lines += [f"- {md_text(where)}: {md_text(why)} ({n})" for why, n in reasons.items()]
    return head + "\n".join(lines)


def _peaks(summary) -> str:
    """The largest gripper-lace normal force and joint-limit excess over every episode, or '-' (not measured)."""
    f, x = summary.get("max_grip_force_N"), summary.get("max_joint_excess_rad")
    return "-" if f is None else f"{f:.0f} N, {x:.3f} rad"
