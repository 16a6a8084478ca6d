"""``qubo-bench reproduce``: the seed paper's experiments, re-run by brute force, with a verdict each.

:mod:`.paper_cases` analyses the cases; this module turns the analyses into the table (with the
paper's claim beside each result), a paragraph of explanation per case, the galleries in the
paper's style, and the sweep beyond the paper (:mod:`.sweep`), all written under one directory.
"""

from __future__ import annotations

import os
import time

import numpy as np

from qubo_bench.orientation import face_flips
from qubo_bench.reproduce import paper_cases, sweep
from qubo_bench.report.figures import write_curve
from qubo_bench.report.gallery import Orientation, write_gallery
from qubo_bench.report.writers import Column, Table, to_markdown, write_table

__all__ = ["reproduce_table", "explain", "findings", "case_orientations", "run_reproduce"]

PAPER_SHORT = {
    paper_cases.CLAIM_GOOD: "correct",
    paper_cases.CLAIM_BAD: "attachments inside-out",
    paper_cases.CLAIM_3D_GOOD: "3D (implied): correct",
    paper_cases.CLAIM_3D_BAD: "3D (implied): attachments inside-out",
    paper_cases.CLAIM_INFINITE: "infinite entries",
}


def _reduced_energy(result, spins) -> float:
    """Ẽ(s) = Σ_{i<j} s_i s_j Q_ij, the paper's energy without the diagonal (its eq. for Ẽ)."""
    Q = result.model.problem.Q
    s = np.asarray(spins, dtype=np.float64)
    return float((s @ Q @ s - np.trace(Q)) / 2.0)


def reproduce_table(results) -> Table:
    """One row per case: energies at the truth and the optimum, agreement, the paper's claim, verdict."""
    rows = []
    for r in results:
        rows.append({
            "case": r.case.title,
            "family": r.case.family,
            "seed": r.seed,
            "dim": r.instance.dim,
            "n": r.n,
            "eps_rel": r.eps_rel,
            "energy_input": r.energy_input,
            "energy_truth": r.energy_truth,
            "energy_optimum": r.energy_optimum,
            "energy_excess": r.energy_truth - r.energy_optimum,
            "reduced_truth": _reduced_energy(r, r.truth_spins),
            "reduced_optimum": _reduced_energy(r, r.optimum_spins),
            "minimizers": r.degeneracy,
            "truth_is_minimizer": r.truth_is_minimizer,
            "standing": r.standing,
            "accuracy": r.scores["accuracy"],
            "accuracy_up_to_flip": r.scores["accuracy_up_to_flip"],
            "wrong_parts": ", ".join(r.wrong_parts) or "none",
            "coincident_pairs": r.n_coincident_pairs,
            "finite_part_standing": r.finite_part_standing,
            "stable_over_eps": len(set(r.eps_standings.values()) | {r.standing}) == 1,
            "eps_standings": "; ".join(f"{e:g}: {v}" for e, v in r.eps_standings.items()),
            "paper": PAPER_SHORT.get(r.case.claim, r.case.claim),
            "verdict": r.verdict,
        })
    return Table(
        name="reproduce",
        title="The seed paper's experiments by exhaustive minimization: energy at the truth and at the "
              "optimum, whether they agree, and the paper's claim beside it.",
        columns=[
            Column("case", "case", ""), Column("n", "n", "d"),
            Column("energy_truth", "E(truth)", ".5g"), Column("energy_optimum", "E*", ".5g"),
            Column("energy_excess", "E(truth) − E*", ".3g"),
            Column("reduced_truth", "Ẽ(truth)", ".4g"), Column("reduced_optimum", "Ẽ*", ".4g"),
            Column("minimizers", "minimizers", "d"), Column("standing", "argmin = truth", ""),
            Column("accuracy", "accuracy", ".3f"), Column("wrong_parts", "wrong parts", ""),
            Column("finite_part_standing", "Q_fin: argmin = truth", ""),
            Column("stable_over_eps", "same for all ε", ""),
            Column("paper", "paper says", ""), Column("verdict", "paper's claim", ""),
        ],
        rows=rows,
        notes=[
            "E = sᵀQ(ε)s with ε = " + ", ".join(sorted({f"{r.eps_rel:g}" for r in results}))
            + " of the bounding-box diagonal, diagonal included (a constant "
            "regularized self-energy); Ẽ = Σ_{i<j} s_i s_j Q_ij is the paper's energy without the "
            "diagonal. 'argmin = truth' is up to a global flip (the energy cannot see it); accuracy is "
            "area- (length-) weighted after choosing the sign by the winding number. minimizers counts "
            "optimal assignments over {±1}ⁿ (2 = the optimum and its flip). Q_fin = Q(ε) − ln(1/ε)·Λ, "
            "the ε-free finite part. 'same for all ε': the verdict argmin = truth is the same for "
            "ε ∈ {" + ", ".join(f"{e:g}" for e in paper_cases.EPS_VALUES) + "}.",
        ],
    )


def _csv_table(table: Table) -> Table:
    """The same rows with every computed column, for the CSV."""
    keys = list(table.rows[0]) if table.rows else []
    return Table(table.name, table.title, [Column(k, k) for k in keys], table.rows)


def explain(r) -> str:
    """A paragraph on one case: what the paper says, what we find, and why they differ if they do."""
    case = r.case
    parts = [f"**{case.title}** (`{case.family}`, seed {r.seed}, n = {r.n}). The paper: {case.claim}."]
    excess = r.energy_truth - r.energy_optimum
    if r.truth_is_minimizer:
        parts.append(f"We find the truth among the minimizers: E(truth) = E* = {r.energy_optimum:.6g}"
                     + (" (unique up to the global flip)" if r.unique_truth else "")
                     + f"; the optimum found has accuracy {r.scores['accuracy']:.1%} after choosing the sign "
                     "by the winding number.")
    else:
        wrong = ", ".join(r.wrong_parts) or "no single part"
        parts.append(f"We find argmin E ≠ truth: E(truth) − E* = {excess:.4g} > 0, and the optimum reverses "
                     f"{wrong} (accuracy {r.scores['accuracy_up_to_flip']:.1%} up to a flip).")
        if r.wrong_parts and set(r.wrong_parts) <= set(r.attachment_parts):
            parts.append("Only attachments are wrong: a small open attachment is a dipole (2D) or a small "
                         "current loop (3D) whose preferred direction comes from its far-field interaction "
                         "with the body's boundary, not from its true orientation (MATH.md §9).")
    if r.degeneracy > 2:
        parts.append(f"The minimum is degenerate ({r.degeneracy} optimal assignments): "
                     + (f"{r.n_closed_patches} closed patch(es)"
                        + (f" ({', '.join(r.closed_parts)})" if r.closed_parts else "")
                        + " have a zero row of Q, so the energy cannot orient them at all; brute force returns "
                        "one of the minimizers arbitrarily."
                        if r.n_closed_patches else "the energy cannot decide between them."))
    if r.n_coincident_pairs:
        parts.append(f"{r.n_coincident_pairs} pair(s) of patches share boundary geometrically (Λ_ij ≠ 0): "
                     "those entries are infinite in the paper's formulation. With ε, the ln(1/ε)·Λ term "
                     "dominates and makes coincident boundaries cancel first (edge consistency, MATH.md §5); "
                     "the finite part Q_fin alone "
                     + ("also gives the truth." if r.finite_part_standing == r.standing else
                        "does not give the truth, so the result depends on how the divergent entries are "
                        "treated: dropping them, as 'keeping the finite entries' would, loses the information "
                        "that orients this case."))
    else:
        parts.append("No two patch boundaries coincide (Λ has no off-diagonal entry), so our Q(ε) differs from "
                     "the paper's converged finite entries only by O(ε²) off the diagonal and by a constant on it: "
                     "the regularization cannot be the source of any difference here"
                     + (", and Q_fin gives the same verdict." if r.finite_part_standing == r.standing
                        else "; yet Q_fin's verdict differs, so the O(ε²) terms matter at this ε."))
    changes = [f"{e:g} ({v})" for e, v in r.eps_standings.items() if v != r.standing]
    if changes:
        parts.append("The verdict depends on ε: the truth's standing changes at ε = " + ", ".join(changes) + ".")
    verdict = r.verdict
    if verdict == "holds":
        parts.append("The paper's claim holds.")
    elif verdict == "partly":
        parts.append("The paper's claim holds only in part: "
                     + ("the truth ties with other minimizers." if r.truth_is_minimizer else
                        "the optimum is wrong, but not only on the attachments."))
    elif case.expects_truth:
        parts.append("This contradicts the paper's claim.")
    else:
        parts.append("This contradicts the paper's claim: the attachments come out right here. "
                     + ("The paper's torso figure is not in its source, so the torso is our generator's; "
                        if r.instance.dim == 2 else "The paper shows no 3D case; ")
                     + "whether small attachments flip depends on their size and placement relative to the "
                     "body's boundary (see the sweep below).")
    return " ".join(parts)


def findings(results, sweep_rows) -> list:
    """The main findings as Markdown bullets, computed from the case results and the sweep rows."""
    lines = []
    good = [r for r in results if r.case.expects_truth and not r.n_coincident_pairs]
    if good:
        unique = sum(r.unique_truth for r in good)
        lines.append(f"- Solids with missing pieces (boundaries apart): the truth is the unique minimizer "
                     f"(up to the global flip) in {unique} of {len(good)} cases, 2D and 3D.")
    bad = [r for r in results if not r.case.expects_truth]
    for r in bad:
        excess = r.energy_truth - r.energy_optimum
        relative = excess / abs(r.energy_optimum) if r.energy_optimum else float("nan")
        lines.append(f"- {r.case.title}: " + (
            f"the optimum reverses {', '.join(r.wrong_parts) or 'nothing'}; E(truth) exceeds E* by {excess:.3g} "
            f"({relative:.1%} of E*, whose constant diagonal part dominates)."
            if not r.truth_is_minimizer else f"the truth is a minimizer ({r.standing})."))
    coincident = [r for r in results if r.n_coincident_pairs]
    for r in coincident:
        lines.append(f"- {r.case.title}: with ε the truth is a minimizer ({r.standing}); the ε-free finite part "
                     f"Q_fin alone gives '{r.finite_part_standing}'. Coincident boundaries are decided by the "
                     "divergent ln(1/ε)·Λ term, which 'keeping the finite entries' would drop.")
    by_point = {}
    for row in sweep_rows:
        by_point.setdefault((row["family"], row["knob"]), {}).setdefault(row["value"], []).append(row["truth_is_minimizer"])
    for (family, knob), points in by_point.items():
        shares = {v: sum(x) / len(x) for v, x in sorted(points.items())}
        lo, hi = min(shares), max(shares)
        least, most = min(shares.values()), max(shares.values())
        spread = f"{least:.0%}" if least == most else f"{least:.0%} to {most:.0%}"
        lines.append(f"- Sweep {family}.{knob} over {lo:g}–{hi:g}: the truth minimizes E in {spread} of the "
                     f"instances ({shares[lo]:.0%} at {lo:g}, {shares[hi]:.0%} at {hi:g}).")
    return lines


def case_orientations(r) -> list:
    """Input | energy optimum | truth for the galleries, each with its energy."""
    patches = r.model.patches
    inst = r.instance
    return [
        Orientation("input", np.zeros(inst.n_faces, bool), r.energy_input),
        Orientation("energy optimum", face_flips(patches, r.optimum_spins), r.energy_optimum),
        Orientation("truth", inst.truth_flipped.copy(), r.energy_truth),
    ]


def run_reproduce(out_dir, *, quick=False, seeds=None, progress=None) -> dict:
    """Run every case and the sweep; write README.md, tables, galleries and sweep figures.

    Parameters
    ----------
    out_dir : path
    quick : bool
        The reduced setting (:data:`paper_cases.QUICK_CASES`, :data:`sweep.QUICK_SWEEPS`, 2 seeds).
    seeds : sequence of int, optional
        Seeds of the sweep (default 12, or 2 when ``quick``).
    progress : callable, optional
        Called with one line of text per finished step.

    Returns
    -------
    dict
        ``results`` (CaseResult list), ``sweep_rows``, ``paths`` (written files), ``readme``.
    """
    say = progress or (lambda text: None)
    cases = paper_cases.QUICK_CASES if quick else paper_cases.CASES
    sweeps = sweep.QUICK_SWEEPS if quick else sweep.SWEEPS
    seeds = list(range(2 if quick else 12)) if seeds is None else list(seeds)
    solver = paper_cases.exact_solver()
    started = time.perf_counter()
    results = []
    for case in cases:
        t0 = time.perf_counter()
        results.append(paper_cases.analyse_case(case, solver=solver))
        say(f"{case.key}: n = {results[-1].n}, verdict {results[-1].verdict} ({time.perf_counter() - t0:.1f} s)")
    sweep_rows = []
    for sw in sweeps:
        t0 = time.perf_counter()
        sweep_rows += sweep.run_sweep(sw, seeds, solver=solver)
        say(f"sweep {sw.family}.{sw.knob}: {len(sw.values)} values x {len(seeds)} seeds "
            f"({time.perf_counter() - t0:.1f} s)")

    os.makedirs(out_dir, exist_ok=True)
    figure_dir = os.path.join(out_dir, "figures")
    table = reproduce_table(results)
    sweep_tab = sweep.sweep_table(sweep_rows)
    paths = list(write_table(table, out_dir, formats=("md", "tex")).values())
    paths += list(write_table(_csv_table(table), out_dir, formats=("csv",)).values())
    paths += list(write_table(sweep_tab, out_dir).values())

    galleries = []
    for dim in (2, 3):
        rows = [(r.case.title, r.instance, case_orientations(r)) for r in results if r.instance.dim == dim]
        if rows:
            name = f"gallery_{dim}d"
            paths += write_gallery(rows, figure_dir, name, dim=dim)
            galleries.append((dim, name))
    groups = []
    for group in dict.fromkeys(sw.group for sw in sweeps):
        curve = sweep.sweep_curve(sweeps, sweep_rows, group)
        paths += write_curve(curve, figure_dir)
        groups.append(curve.name)
    elapsed = time.perf_counter() - started

    holds = sum(r.verdict == "holds" for r in results)
    lines = [
        "# Reproducing the seed paper",
        "",
        "Takayama, Jacobson, Kavan, Sorkine-Hornung: *Consistently orienting facets in polygon meshes by "
        "minimizing the Dirichlet energy of generalized winding numbers*. Every case below is generated "
        "with ground truth, assembled with the boundary method (ε = "
        + ", ".join(sorted({f"{r.eps_rel:g}" for r in results})) + " of the bounding-box diagonal, "
        "MATH.md §5) and minimized by exhaustive search, as in the paper.",
        "",
        f"Regenerate with `qubo-bench reproduce -o {out_dir}"
        f"{' --quick' if quick else ''}` ({elapsed:.0f} s on this machine).",
        "",
        "## Summary",
        "",
        f"The paper's claim holds on {holds} of {len(results)} cases"
        + ("." if holds == len(results) else
           f"; {', '.join(r.case.title for r in results if r.verdict != 'holds')}: see below."),
        "",
        *findings(results, sweep_rows),
        "",
        to_markdown(table),
        "Also as [CSV](reproduce.csv) (every column, including E(input) and the ε verdicts) and "
        "[LaTeX](reproduce.tex).",
        "",
        "## Case by case",
        "",
    ]
    for r in results:
        lines += [explain(r), ""]
    lines += ["## Figures in the paper's style", "",
              "Input | energy optimum | truth, side by side as in the paper's figures. 2D: polylines over "
              "the winding number w as a colour map (red w > 0, blue w < 0, white w = 0), arrows giving "
              "each segment's direction, green where it is opposite to the truth, and the energy below. "
              "Unlike the paper, the colour map is the same in every panel, so panels compare. 3D: faces "
              "blue where oriented as in the truth, red where opposite. The paper's own figures are not in "
              "its source text, so its printed energies cannot be compared number for number.", ""]
    for dim, name in galleries:
        lines += [f"![{dim}D gallery](figures/{name}.png)", "", f"[PDF](figures/{name}.pdf)", ""]
    lines += ["## Beyond the paper: attachment size and gap width", "",
              "How often the energy's optimum is the truth (up to a global flip) over generated instances, "
              f"{len(seeds)} seeds per point.", "", to_markdown(sweep_tab),
              "[CSV](sweep.csv) · [LaTeX](sweep.tex)", ""]
    for name in groups:
        lines += [f"![{name}](figures/{name}.png)", ""]
    readme = os.path.join(out_dir, "README.md")
    with open(readme, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines).rstrip() + "\n")
    paths.append(readme)
    return {"results": results, "sweep_rows": sweep_rows, "paths": paths, "readme": readme}
