"""Success-rate table beside the study's Table 1, and example paths like its Fig. 4.

Everything here is computed from the evaluation record (``pipeline.stages.usv_evaluate``) only.
A cell "reproduces" when the study's number lies inside our 95 % bootstrap interval.
"""

from __future__ import annotations

import csv
import io
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.usv.evaluate import PAPER_SUCCESS, bootstrap_success  # noqa: E402

LABEL = {"gail": "IL", "trpo": "RL"}


def summarise(evaluation: dict[str, Any], rng: np.random.Generator, n_boot: int = 2000,
              level: float = 0.95) -> list[dict[str, Any]]:
    """One row per (setup, method): mean success, interval, per-seed rates, the study's value."""
    rows = []
    for setup in evaluation["setups"]:
        for method in evaluation["methods"]:
            runs = sorted((r for r in evaluation["runs"] if r["setup"] == setup and r["method"] == method),
                          key=lambda r: r["seed"])
            succ = np.array([r["success"] for r in runs], dtype=float)
            mean, lo, hi = bootstrap_success(succ, rng, n_boot, level)
            paper = PAPER_SUCCESS[setup][method]
            rows.append({
                "setup": setup, "method": method, "success": 100 * mean, "ci_low": 100 * lo,
                "ci_high": 100 * hi, "per_seed": [round(100 * float(s.mean()), 1) for s in succ],
                "paper": paper, "reproduced": bool(100 * lo - 1e-9 <= paper <= 100 * hi + 1e-9),
                "min_pole_worst": float(min(min(r["min_pole"]) for r in runs)),
                "collisions": int(sum(e == "collision" for r in runs for e in r["end"])),
            })
    return rows


def qualitative_claims(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The study's two headline claims, checked on our means."""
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


def table_markdown(rows: list[dict[str, Any]], evaluation: dict[str, Any], level: float) -> str:
    pct = int(round(level * 100))
    g_form = ("normalised, G = exp(-d^2 / 2 sigma^2) / (sigma sqrt(2 pi))" if evaluation["reward_normalised"]
              else "unnormalised, G = exp(-d^2 / 2 sigma^2) in [0, 1]")
    lines = [
        "# USV steering: GAIL (IL) vs. pure RL (TRPO)",
        "",
        f"Success over {evaluation['n_episodes']} fixed validation starts x seeds {evaluation['seeds']}; "
        f"{pct} % two-level bootstrap interval (seeds, starts). RL reward Gaussian form: {g_form}. "
        "'Reproduced' = the study's value lies inside our interval.",
        "",
        f"| setup | method | success % | {pct} % CI | per seed | study % | reproduced | collisions | closest approach (m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['setup']} | {LABEL[r['method']]} | {r['success']:.1f} | "
                     f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}] | {', '.join(map(str, r['per_seed']))} | "
                     f"{r['paper']:.1f} | {'yes' if r['reproduced'] else 'no'} | {r['collisions']} | "
                     f"{r['min_pole_worst']:.1f} |")
    expert = evaluation["expert"]
    lines += ["", f"Scripted expert on the same starts: {100 * np.mean(expert['success']):.1f} % success.", ""]
    for c in qualitative_claims(rows):
        lines.append(f"- Claim: {c['claim']}: {'holds' if c['holds'] else 'does not hold'} here.")
    return "\n".join(lines) + "\n"


def table_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    fields = ["setup", "method", "success", "ci_low", "ci_high", "per_seed", "paper", "reproduced",
              "collisions", "min_pole_worst"]
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({**{k: r[k] for k in fields}, "per_seed": " ".join(map(str, r["per_seed"])),
                    "success": f"{r['success']:.2f}", "ci_low": f"{r['ci_low']:.2f}",
                    "ci_high": f"{r['ci_high']:.2f}", "min_pole_worst": f"{r['min_pole_worst']:.2f}"})
    return buf.getvalue()


def metrics(rows: list[dict[str, Any]], evaluation: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"reward_normalised": evaluation["reward_normalised"], "seeds": evaluation["seeds"],
                           "expert_success": float(100 * np.mean(evaluation["expert"]["success"]))}
    for r in rows:
        key = f"{r['setup']}_{LABEL[r['method']]}"
        out[key] = {"success": round(r["success"], 2), "ci_low": round(r["ci_low"], 2),
                    "ci_high": round(r["ci_high"], 2), "paper": r["paper"], "reproduced": r["reproduced"]}
    return out


PANELS = [  # (title, source, setup, success wanted)
    ("(a) expert", "expert", None, True),
    ("(b) IL categorical-positional, success", "gail", "categorical_positional", True),
    ("(c) IL categorical-radar, success", "gail", "categorical_radar", True),
    ("(d) RL gaussian-radar, success", "trpo", "gaussian_radar", True),
    ("(e) IL gaussian-positional, failure", "gail", "gaussian_positional", False),
    ("(f) IL gaussian-radar, failure", "gail", "gaussian_radar", False),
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
        for i, s in enumerate(rec["success"]):
            key = (source, setup, rec.get("seed"), i)
            if bool(s) == success and key not in exclude:
                return rec, i, key
    return None


def plot_paths(evaluation: dict[str, Any], path) -> None:
    """Six panels of example paths; blue circle start, green X goal, red triangle pole.

    A failure panel whose setup never failed shows another setup's IL failure, one not already
    in an earlier panel, and says so in its title.
    """
    fig, axes = plt.subplots(2, 3, figsize=(13, 8.5))
    shown = set()
    for ax, (title, source, setup, success) in zip(axes.flat, PANELS):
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
