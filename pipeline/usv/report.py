"""Success-rate table beside the study's Table 1, and example paths like its Fig. 4.

Everything here is computed from the evaluation record (``pipeline.stages.usv_evaluate``) and the
configuration it was made with. The table's rule is first-pass success on the study's 15 starts
(pooled over seeds), with a Wilson interval widened by the seeds' spread (:func:`pipeline.usv.stats.pool_seeds`);
the lenient rule, sampled actions and the extended and shifted start sets stand beside it. Each
cell is compared with the study's k/15 by Fisher's exact test on the effective counts
(:func:`pipeline.usv.stats.paper_verdict`).
"""

from __future__ import annotations

import csv
import io
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.usv.algorithms.registry import METHODS  # noqa: E402
from pipeline.usv.stats import (PAPER_EPISODES, PAPER_SUCCESS, compare_pooled, paper_count,  # noqa: E402
                                paper_verdict, pool_seeds)

LABEL = {name: m.label for name, m in METHODS.items()}  # the study's names
RULE_KEY = {"first_pass": "success_first_pass", "lenient": "success"}


def _pooled(runs: list[dict], key: str, part: str | None = None) -> tuple[int, int]:
    flags = [bool(f) for r in runs for f in (r[part] if part else r)[key]] if runs else []
    return int(sum(flags)), len(flags)


def _by_seed(runs: list[dict], key: str, part: str | None = None, level: float = 0.95):
    """:func:`pipeline.usv.stats.pool_seeds` of the runs' (one per seed) ``key`` flags."""
    counts = [_pooled([r], key, part) for r in runs]
    return pool_seeds([k for k, _ in counts], [n for _, n in counts], level)


def summarise(evaluation: dict[str, Any], level: float = 0.95) -> list[dict[str, Any]]:
    """One row per (setup, method): first-pass success on the study's starts (pooled over seeds)
    with its seed-aware interval (:func:`pipeline.usv.stats.pool_seeds`) and per-seed rates, the
    lenient rule, sampled actions, the extended and shifted sets, the study's value and the
    verdict against it."""
    rows = []
    main = RULE_KEY["first_pass"]
    for setup in evaluation["setups"]:
        for method in evaluation["methods"]:
            runs = sorted((r for r in evaluation["runs"] if r["setup"] == setup and r["method"] == method),
                          key=lambda r: r["seed"])
            pooled = _by_seed(runs, main, level=level)
            k, n = pooled.k, pooled.n
            paper = PAPER_SUCCESS.get(setup, {}).get(method)  # None: a method beyond the study
            verdict, p = (paper_verdict(pooled, paper_count(paper), level=level) if paper is not None
                          else ("beyond the study", float("nan")))
            row = {
                "setup": setup, "method": method, "k": k, "n": n, "success": 100 * k / n, "ci_low": 100 * pooled.low,
                "ci_high": 100 * pooled.high, "deff": pooled.deff, "n_eff": pooled.n_eff,
                "per_seed": [round(100 * float(np.mean(r[main])), 1) for r in runs],
                "lenient": 100 * np.divide(*_pooled(runs, RULE_KEY["lenient"])),
                "paper": paper, "paper_k": paper_count(paper) if paper is not None else None, "fisher_p": p,
                "verdict": verdict,
                "min_pole_worst": float(min(min(r["min_pole"]) for r in runs)),
                "collisions": int(sum(e == "collision" for r in runs for e in r["end"])),
            }
            for part in ("sampled", "extended", "shifted"):
                if all(part in r for r in runs):
                    q = _by_seed(runs, main, part, level)
                    row[part] = {"success": 100 * q.rate, "ci_low": 100 * q.low, "ci_high": 100 * q.high, "n": q.n,
                                 "deff": q.deff}
            rows.append(row)
    return rows


def qualitative_claims(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The study's two headline claims, checked on our first-pass rates."""
    by = {(r["setup"], r["method"]): r for r in rows}
    setups = sorted({r["setup"] for r in rows})
    claims = []
    rl = [by[(s, "trpo")] for s in setups if (s, "trpo") in by]
    if rl:
        claims.append({"claim": "pure RL succeeds in 100 % of validation episodes in every setup",
                       "holds": all(r["success"] >= 100 - 1e-9 for r in rl)})
    pairs = [(by[(s, "gail")], by[(s, "trpo")]) for s in setups if (s, "gail") in by and (s, "trpo") in by]
    if pairs:
        claims.append({"claim": "IL (GAIL) is at most as successful as pure RL in every setup",
                       "holds": all(il["success"] <= rl_["success"] + 1e-9 for il, rl_ in pairs)})
    return claims


def _p(p: float) -> str:
    return f"{p:.3f}" if np.isfinite(p) else "-"


def _paper(r: dict) -> str:
    return "-" if r["paper"] is None else f"{r['paper']:.1f} ({r['paper_k']}/15)"


def _ci(d: dict | None) -> str:
    return "-" if d is None else f"{d['success']:.1f} [{d['ci_low']:.1f}, {d['ci_high']:.1f}]"


def table_markdown(rows: list[dict[str, Any]], evaluation: dict[str, Any], level: float,
                   usv: dict[str, Any] | None = None) -> str:
    pct = int(round(level * 100))
    g_form = ("normalised, G = exp(-d^2 / 2 sigma^2) / (sigma sqrt(2 pi)), as in the study's equations 3-4"
              if evaluation["reward_normalised"] else "unnormalised, G = exp(-d^2 / 2 sigma^2) (not the study's form)")
    sets = evaluation.get("sets", {})
    ext, shf = sets.get("extended", {}), sets.get("shifted", {})
    lines = [
        "# USV steering: GAIL (IL) vs. pure RL (TRPO), and behavioural cloning (BC, beyond the study)"
        if "bc" in evaluation.get("methods", []) else "# USV steering: GAIL (IL) vs. pure RL (TRPO)",
        "",
        f"First-pass success (the vessel passes within 10 m of the goal on its first approach and never within "
        f"10 m of the pole) on the study's {evaluation['n_episodes']} validation starts, deterministic actions, "
        f"pooled over seeds {evaluation['seeds']}, with a {pct} % interval that counts the seeds' spread: Wilson's on "
        "the effective sample n_eff = n / deff, deff (Kish's design effect, each seed a cluster) the variance of "
        "the pooled rate between seeds over the binomial variance, at least 1, at most the starts per seed; "
        "per-seed rates beside. "
        "Lenient: the episode ended in the goal circle within the step cap (a miss that loops back counts). "
        f"Sampled: actions drawn from the policy. Extended: {ext.get('n_episodes', '-')} starts spread the same way. "
        f"Shifted: {shf.get('n_episodes', '-')} starts with start-heading noise N(0, {shf.get('heading_noise_deg', '-')} deg) "
        f"and goals shifted sideways up to {shf.get('goal_offset', '-')} m. Verdict against the study's k/"
        f"{PAPER_EPISODES}: not reproduced when Fisher's exact test on the effective counts (k and n over deff, rounded) "
        "finds the rates differ (p < 0.05), reproduced when it does not and our interval lies inside the study's "
        "Wilson interval, else inconclusive. "
        f"RL reward Gaussian form: {g_form}.",
        "",
        f"| setup | method | first pass % [{pct} % CI] (k/n, n_eff) | per seed | lenient % | sampled % | extended % | shifted % | "
        "study % (k/15) | Fisher p | verdict | collisions | closest approach (m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['setup']} | {LABEL[r['method']]} | {_ci(r)} ({r['k']}/{r['n']}, {r['n_eff']:.1f}) | "
                     f"{', '.join(map(str, r['per_seed']))} | {r['lenient']:.1f} | {_ci(r.get('sampled'))} | "
                     f"{_ci(r.get('extended'))} | {_ci(r.get('shifted'))} | {_paper(r)} | "
                     f"{_p(r['fisher_p'])} | **{r['verdict']}** | {r['collisions']} | {r['min_pole_worst']:.1f} |")
    expert = evaluation["expert"]
    fp = expert.get("success_first_pass", expert["success"])
    lines += ["", f"Scripted expert on the same starts: {100 * np.mean(fp):.1f} % first-pass success "
              f"({100 * np.mean(expert['success']):.1f} % lenient).", ""]
    for c in qualitative_claims(rows):
        lines.append(f"- Claim: {c['claim']}: {'holds' if c['holds'] else 'does not hold'} here.")
    curve_lines = curves_markdown(curve_rows(evaluation))
    if curve_lines:
        lines += ["", *curve_lines]
    if usv is not None:
        lines += ["", *setup_notes(usv)]
    return "\n".join(lines) + "\n"


def setup_notes(usv: dict[str, Any]) -> list[str]:
    """What the numbers were made with: demonstration source, simulator constants, budgets."""
    env, exp, train = usv.get("env", {}), usv.get("expert", {}), usv.get("train", {})
    budgets = train.get("total_steps", {})
    gail = usv.get("gail", {})
    gap = {k: v for k, v in (usv.get("demo_gap") or {}).items() if v not in (None, 0, 0.0, False)}
    if gap:
        demos = (f"- **Demonstrations**: {exp.get('n_trajectories', '?')} runs of a *scripted helmsman* recorded under "
                 "conditions unlike the training simulator (" + ", ".join(f"{k} {v}" for k, v in gap.items()) +
                 f"), clearances {exp.get('clearance_min', '?')}-{exp.get('clearance_max', '?')} m. The study "
                 "recorded 35 runs of a manually driven physical USV with a real radar.")
    else:
        demos = (f"- **Demonstrations**: {exp.get('n_trajectories', '?')} runs of a *scripted helmsman in this same "
                 f"simulator and radar renderer*, clearances {exp.get('clearance_min', '?')}-"
                 f"{exp.get('clearance_max', '?')} m, helm noise {exp.get('noise_deg', '?')} deg, kept only when "
                 "successful. The study recorded 35 runs of a manually driven physical USV with a real radar and "
                 "trained in simulation on generated radar images; there is no such demonstration gap here "
                 "(`usv.demo_gap` adds one), which favours IL.")
    cap = env.get("max_yaw_rate_deg")
    inertia = (f"yaw-rate inertia T {env['yaw_time_constant']} s, " + (f"at most {cap} deg/s" if cap else "no rate cap")
               if env.get("yaw_time_constant") else "no yaw-rate inertia")
    current = env.get("current") or [0.0, 0.0]
    drift = f"a current of {list(current)} m/s" if any(current) else "no current"
    return [
        "## How these numbers were made",
        "",
        demos,
        f"- **Simulator**: constant speed {env.get('speed', '?')} m/s, dt {env.get('dt', '?')} s, heading lag "
        f"tau {env.get('tau', '?')} s ({inertia}, {drift}), heading adjustment clipped to +-30 deg "
        f"per step; goal {env.get('goal_distance', '?')} m from the start, goal radius {env.get('goal_radius', '?')} m, "
        f"collision radius {env.get('collision_radius', '?')} m, bounds {env.get('bounds_radius', '?')} m, step cap "
        f"{env.get('max_steps', '?')}; training starts {env.get('start_min', '?')}-{env.get('start_max', '?')} m from "
        f"the pole, heading noise {env.get('heading_noise_deg', '?')} deg, goal offset {env.get('goal_offset', '?')} m; "
        f"radar {env.get('radar_size', '?')} x {env.get('radar_size', '?')} px over +-{env.get('radar_range', '?')} m.",
        f"- **Budgets**: GAIL {budgets.get('gail', '?'):,} and TRPO {budgets.get('trpo', '?'):,} environment steps per "
        f"run; GAIL reward form {gail.get('reward_form', '?')}, absorbing states {gail.get('absorbing', '?')}, "
        + (f"the policy first cloned from the demonstrations by {gail['bc_init']:,} BC updates (not in the study), "
           if gail.get("bc_init") else "the policy starting from random weights (as in the study), ")
        + (f"a gradient penalty of weight {gail['grad_penalty']} on the discriminator (not in the study)"
           if gail.get("grad_penalty") else "no gradient penalty")
        + (f"; BC (beyond the study) {budgets['bc']:,} minibatch updates on the demonstrations, no simulator."
           if "bc" in budgets else "."),
        f"- **RL terminal values**: `usv.reward.absorbing: {usv.get('reward', {}).get('absorbing', '?')}` - a goal "
        "is worth 0 per step for ever after, a collision or leaving the area r_min / (1 - gamma) (-116 with the "
        "normalised reward). The study does not describe this; the ablation `trpo_no_absorbing` measures plain "
        "bootstrapping (false) instead.",
    ]


def table_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    fields = ["setup", "method", "k", "n", "n_eff", "deff", "success", "ci_low", "ci_high", "per_seed", "lenient",
              "sampled", "extended", "shifted", "paper", "paper_k", "fisher_p", "verdict", "collisions", "min_pole_worst"]
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({**{k: r.get(k) for k in fields}, "per_seed": " ".join(map(str, r["per_seed"])),
                    **{k: f"{r[k]:.2f}" for k in ("n_eff", "deff", "success", "ci_low", "ci_high", "lenient",
                                                  "min_pole_worst")},
                    **{k: (f"{r[k]['success']:.2f}" if k in r else "") for k in ("sampled", "extended", "shifted")},
                    "fisher_p": f"{r['fisher_p']:.4f}" if np.isfinite(r["fisher_p"]) else ""})
    return buf.getvalue()


def metrics(rows: list[dict[str, Any]], evaluation: dict[str, Any]) -> dict[str, Any]:
    expert = evaluation["expert"]
    out: dict[str, Any] = {"reward_normalised": evaluation["reward_normalised"], "seeds": evaluation["seeds"],
                           "expert_success": float(100 * np.mean(expert.get("success_first_pass", expert["success"])))}
    for r in rows:
        key = f"{r['setup']}_{LABEL[r['method']]}"
        out[key] = {"success": round(r["success"], 2), "ci_low": round(r["ci_low"], 2),
                    "ci_high": round(r["ci_high"], 2), "deff": round(r["deff"], 2), "lenient": round(r["lenient"], 2),
                    "paper": r["paper"],
                    "fisher_p": round(r["fisher_p"], 4) if np.isfinite(r["fisher_p"]) else None, "verdict": r["verdict"],
                    **{part: round(r[part]["success"], 2) for part in ("sampled", "extended", "shifted") if part in r}}
    return out


def ablation_rows(ablations: list[dict[str, Any]], evaluation: dict[str, Any]) -> list[dict[str, Any]]:
    """Per (variant, setup): first-pass and lenient success of the variant beside the defaults' on
    the same seeds (from ``evaluation``), on the study's starts and on the extended set, with
    Fisher's exact test of variant against default on the study's starts (pooled over seeds, on
    the effective counts of :func:`pipeline.usv.stats.pool_seeds`)."""
    main = RULE_KEY["first_pass"]
    rows = []
    for ab in ablations:
        for setup in ab["setups"]:
            runs = [r for r in ab["runs"] if r["setup"] == setup]
            runs = sorted(runs, key=lambda r: r["seed"])
            base = sorted((r for r in evaluation["runs"]
                           if r["setup"] == setup and r["method"] == ab["method"] and r["seed"] in ab["seeds"]),
                          key=lambda r: r["seed"])
            k, n = _pooled(runs, main)
            row = {"variant": ab["variant"], "note": ab.get("note", ""), "method": ab["method"], "setup": setup,
                   "k": k, "n": n, "success": 100 * k / max(n, 1),
                   "lenient": 100 * np.divide(*_pooled(runs, RULE_KEY["lenient"])) if n else float("nan"),
                   "extended": 100 * np.divide(*_pooled(runs, main, "extended")) if n else float("nan")}
            if base and len(base) == len(runs):
                kd, nd = _pooled(base, main)
                row.update(default_k=kd, default_n=nd, default=100 * kd / nd,
                           default_extended=(100 * np.divide(*_pooled(base, main, "extended"))
                                             if all("extended" in r for r in base) else float("nan")),
                           fisher_p=compare_pooled(_by_seed(runs, main), _by_seed(base, main)))
            rows.append(row)
    return rows


def ablations_markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["# USV ablations: one change at a time against the defaults", "",
             "First-pass success on the study's 15 starts pooled over the seeds (k/n), the lenient rule, and the "
             "extended starts; the defaults' numbers on the same setups and seeds beside them (from the main "
             "runs); Fisher's exact test of variant against default on the 15 starts, on effective counts (k and "
             "n over Kish's design effect of the seeds' spread, as in the main table) so that a seed that fails "
             "together counts once.", "",
             "| variant | method | setup | first pass % (k/n) | default % (k/n) | Fisher p | lenient % | "
             "extended % | default extended % | what changes |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = (f"{r['default']:.1f} ({r['default_k']}/{r['default_n']})" if "default" in r else "-")
        p = f"{r['fisher_p']:.3f}" if "fisher_p" in r else "-"
        de = f"{r['default_extended']:.1f}" if np.isfinite(r.get("default_extended", float("nan"))) else "-"
        lines.append(f"| {r['variant']} | {LABEL[r['method']]} | {r['setup']} | {r['success']:.1f} ({r['k']}/{r['n']}) "
                     f"| {d} | {p} | {r['lenient']:.1f} | {r['extended']:.1f} | {de} | {r['note']} |")
    return "\n".join(lines) + "\n"


PANELS = [  # (title, source, setup, success wanted)
    ("(a) expert", "expert", None, True),
    ("(b) IL categorical-positional, success", "gail", "categorical_positional", True),
    ("(c) IL categorical-radar, success", "gail", "categorical_radar", True),
    ("(d) RL gaussian-radar, success", "trpo", "gaussian_radar", True),
    ("(e) IL gaussian-positional, failure", "gail", "gaussian_positional", False),
    ("(f) IL gaussian-radar, failure", "gail", "gaussian_radar", False),
]
BC_PANELS = [  # beyond the study, when BC was trained: its first validation episode (either outcome)
    ("(g) BC categorical-positional", "bc", "categorical_positional", None),
    ("(h) BC categorical-radar", "bc", "categorical_radar", None),
    ("(i) BC gaussian-radar", "bc", "gaussian_radar", None),
]


def _pick(evaluation, source, setup, success, exclude=frozenset()):
    """First episode (lowest seed, then start index) of the requested kind not in ``exclude``,
    as ``(record, index, key)``; None if there is none."""
    if source == "expert":
        recs = [evaluation["expert"]]
    else:
        recs = sorted((r for r in evaluation["runs"] if r["method"] == source and r["setup"] == setup),
                      key=lambda r: r["seed"])
    for rec in recs:
        for i, s in enumerate(rec.get("success_first_pass", rec["success"])):
            key = (source, setup, rec.get("seed"), i)
            if (success is None or bool(s) == success) and key not in exclude:
                return rec, i, key
    return None


def plot_paths(evaluation: dict[str, Any], path) -> None:
    """Six panels of example paths (nine with BC); blue circle start, green X goal, red triangle pole.

    A failure panel whose setup never failed shows another setup's IL failure, one not already
    in an earlier panel, and says so in its title.
    """
    panels = PANELS + (BC_PANELS if "bc" in evaluation.get("methods", []) else [])
    rows = len(panels) // 3
    fig, axes = plt.subplots(rows, 3, figsize=(13, 4.25 * rows))
    shown = set()
    for ax, (title, source, setup, success) in zip(axes.flat, panels):
        ax.set_title(title, fontsize=10)
        ax.set_aspect("equal")
        picked = _pick(evaluation, source, setup, success, shown)
        if picked is None and source == "gail" and not success:  # show another setup's IL failure
            for other in evaluation["setups"]:
                picked = _pick(evaluation, source, other, success, shown)
                if picked is not None:
                    ax.set_title(f"{title}: none recorded;\nshown: IL {other.replace('_', '-')}, failure", fontsize=9)
                    break
        if picked is None:
            ax.text(0.5, 0.5, "no such episode recorded", ha="center", va="center", transform=ax.transAxes)
            ax.set_xticks([]), ax.set_yticks([])
            continue
        rec, i, key = picked
        shown.add(key)
        p = np.asarray(rec["paths"][i])
        g = np.asarray(rec["goal"][i])
        ax.plot(p[:, 0], p[:, 1], "-", color="0.25", lw=1.5)
        ax.plot(p[0, 0], p[0, 1], "o", color="tab:blue", ms=9)
        ax.plot(g[0], g[1], "x", color="tab:green", ms=11, mew=3)
        ax.plot(0, 0, "^", color="tab:red", ms=10)
        t = np.linspace(0, 2 * np.pi, 100)
        ax.plot(10 * np.cos(t), 10 * np.sin(t), ":", color="tab:red", lw=0.8)
        ax.plot(g[0] + 10 * np.cos(t), g[1] + 10 * np.sin(t), ":", color="tab:green", lw=0.8)
        ax.set_xlabel(f"x (m); ended: {rec['end'][i]}, closest approach {rec['min_pole'][i]:.1f} m", fontsize=8)
        pts = np.vstack([p, g[None], np.zeros((1, 2))])
        centre = (pts.max(0) + pts.min(0)) / 2
        half = (pts.max(0) - pts.min(0)).max() / 2 + 20.0  # a square window, 20 m margin
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


CURVE_SET = "extended"  # the curves' start set: 200 starts, a smaller sampling error than the study's 15
FLAT_WITHIN = 0.05  # a curve has flattened once it stays within this of its last value


def curves(evaluation: dict[str, Any], setup: str, method: str, start_set: str = CURVE_SET) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, rates)`` of one setup and method's learning curves, rates (seeds, points) on
    ``start_set``; empty arrays where the runs recorded none (or not at the same budgets)."""
    recs = sorted((r for r in evaluation["runs"] if r["setup"] == setup and r["method"] == method),
                  key=lambda r: r["seed"])
    per_seed = [r.get("curve") or [] for r in recs]
    if not per_seed or not all(per_seed) or len({tuple(p["steps"] for p in c) for c in per_seed}) != 1:
        return np.zeros(0), np.zeros((0, 0))
    return (np.array([p["steps"] for p in per_seed[0]]),
            np.array([[p[start_set] for p in c] for c in per_seed], dtype=np.float64))


def flattens_at(steps: np.ndarray, mean: np.ndarray, within: float = FLAT_WITHIN) -> int:
    """The first budget from which the mean curve (at least one point) stays within ``within`` of
    its last value."""
    off = np.abs(mean - mean[-1]) > within + 1e-12
    later = np.flatnonzero(off)
    return int(steps[later[-1] + 1]) if later.size else int(steps[0])


def curve_rows(evaluation: dict[str, Any]) -> list[dict[str, Any]]:
    """Per setup and method: the mean curve's first, best and last rate and where it flattens."""
    rows = []
    for setup in evaluation["setups"]:
        for method in evaluation["methods"]:
            steps, rates = curves(evaluation, setup, method)
            if len(steps) == 0:
                continue
            mean = rates.mean(0)
            rows.append({"setup": setup, "method": method, "label": METHODS[method].label,
                         "budget": int(steps[-1]), "start": float(mean[0]), "best": float(mean.max()),
                         "best_at": int(steps[int(mean.argmax())]), "last": float(mean[-1]),
                         "flattens_at": flattens_at(steps, mean), "seeds": len(rates)})
    return rows


def curves_markdown(rows: list[dict[str, Any]]) -> list[str]:
    """The learning-curve table for ``table.md`` (nothing when no run recorded a curve)."""
    if not rows:
        return []
    lines = ["## Learning curves", "",
             f"First-pass success on the {CURVE_SET} starts (deterministic actions) measured during training, mean over "
             f"seeds; `reports/usv/curves.png` draws every seed. Flattens at: the first budget from which the mean "
             f"stays within {FLAT_WITHIN * 100:.0f} points of its last value. Budgets are environment steps (BC: "
             "minibatch updates; GAIL's count starts after any behavioural-cloning initialisation).", "",
             "| setup | method | budget | % at 0 | best % (at) | last % | flattens at |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        flat = (f"{r['flattens_at']:,}" if r["flattens_at"] < r["budget"]
                else "not within the budget (the last point moved)")
        lines.append(f"| {r['setup']} | {r['label']} | {r['budget']:,} | {r['start'] * 100:.1f} | "
                     f"{r['best'] * 100:.1f} ({r['best_at']:,}) | {r['last'] * 100:.1f} | {flat} |")
    return lines


def plot_curves(evaluation: dict[str, Any], path) -> None:
    """One panel per setup: first-pass success on the curve start set against training budget, a
    thin line per seed and a thick mean per method; BC (updates, not environment steps) beneath."""
    setups = list(evaluation["setups"])
    env_methods = [m for m in evaluation["methods"] if m != "bc"]
    rows = 2 if "bc" in evaluation["methods"] else 1
    fig, axes = plt.subplots(rows, len(setups), figsize=(4.2 * len(setups), 3.4 * rows), squeeze=False)
    colours = {"gail": "tab:orange", "trpo": "tab:blue", "bc": "tab:green"}
    for j, setup in enumerate(setups):
        for row, methods in enumerate([env_methods, ["bc"]][:rows]):
            ax = axes[row, j]
            for method in methods:
                steps, rates = curves(evaluation, setup, method)
                if len(steps) == 0:
                    continue
                for r in rates:
                    ax.plot(steps, r * 100, "-", color=colours.get(method), lw=0.7, alpha=0.45)
                ax.plot(steps, rates.mean(0) * 100, "-", color=colours.get(method), lw=2.2,
                        label=f"{METHODS[method].label} ({len(rates)} seeds)")
            ax.set_ylim(-3, 103)
            ax.grid(alpha=0.3)
            ax.set_title(setup.replace("_", " "), fontsize=10)
            ax.set_xlabel("minibatch updates" if methods == ["bc"] else "environment steps", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"first-pass success, {CURVE_SET} starts (%)", fontsize=9)
            if ax.lines:
                ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
