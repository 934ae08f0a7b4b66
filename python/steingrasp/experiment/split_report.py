"""The report of a run on a frozen split (``docs/splits.md``): success with intervals, paired
differences, failures by reason, and the object shapes that are hard.

Every figure is computed from the task shards of one run folder (``<run>/shards/*.json``) and
its ``runs.json`` (the commits that ran it). Only groups that every method finished count, so
the methods are compared on the same groups. Intervals are 95 % percentile bootstraps over
**objects** (a cluster bootstrap: an object's views are not independent of each other), with
a fixed seed; a paired difference is resampled the same way, group by group.
"""

from __future__ import annotations

import collections
import json
from pathlib import Path

import numpy as np

from ..sim import REASONS, shown_reasons
from .categories import categories_table, summarise_categories
from .plotting import legend_outside, method_colors
from .run import load_task_shard, seeds_needed

#: Shape bins of the procedural objects (cm): height on the table and narrowest footprint.
HEIGHT_BINS = ((0.0, 4.0, "under 4 cm tall (slabs)"), (4.0, 8.0, "4-8 cm"), (8.0, 99.0, "8 cm+"))
FOOTPRINT_BINS = ((0.0, 4.5, "under 4.5 cm across"), (4.5, 6.0, "4.5-6 cm"), (6.0, 99.0, "6 cm+"))
#: Bootstrap draws and seed.
DRAWS, SEED = 4000, 0


#: The object sources a report tells apart, in its columns' order.
SOURCES = ("procedural", "ycb", "household", "robosuite")


def source_of(obj: str) -> str:
    """``"procedural"`` for a ``pb_NNN`` object, ``"household"`` for ``hh_…``, ``"robosuite"``
    for ``rs_…``, else ``"ycb"``."""
    from ..objects.procedural import is_procedural

    if is_procedural(obj):
        return "procedural"
    return {"hh_": "household", "rs_": "robosuite"}.get(obj[:3], "ycb")


def load_run(run_dir) -> tuple[list[dict], list[dict]]:
    """The readable task shards of a run and its invocations (``runs.json``, may be empty)."""
    run = Path(run_dir)
    shards = []
    for p in sorted((run / "shards").glob("*.json")):
        try:
            shards.append(load_task_shard(p))
        except ValueError:
            continue
    try:
        runs = json.loads((run / "runs.json").read_text())
    except (OSError, ValueError):
        runs = []
    return shards, runs


def complete_rates(
    shards: list[dict], seeds: int | None = None, key: str = "success"
) -> tuple[dict, dict, int]:
    """``({method: {group: rate}}, {group: object}, seeds)`` over the groups every method
    finished with ``seeds`` seeds (default: the run's number, the largest a shard was asked
    for), each rate the mean of the records' ``key`` over the first ``seeds`` trials
    (``"probability"``: the success probabilities of ``steingrasp experiment score``; a
    group counts only where all of them are there)."""
    seeds = int(seeds) if seeds else max(int(s["seeds"]) for s in shards)
    rates: dict = collections.defaultdict(dict)
    obj = {}
    for s in shards:
        if len(s["records"]) >= seeds_needed(s["method"], seeds):
            recs = s["records"][: seeds_needed(s["method"], seeds)]
            if any(key not in r for r in recs):
                continue
            rates[s["method"]][s["group_name"]] = float(np.mean([r[key] for r in recs]))
            obj[s["group_name"]] = s["object"]
    common = set.intersection(*(set(r) for r in rates.values())) if rates else set()
    return {m: {g: r[g] for g in sorted(common)} for m, r in rates.items()}, obj, seeds


def cluster_bootstrap(values: dict, obj: dict, draws: int = DRAWS, seed: int = SEED) -> list:
    """95 % interval of the mean over groups of ``values`` ``{group: x}``, resampling objects."""
    by_obj = collections.defaultdict(list)
    for g, v in values.items():
        by_obj[obj[g]].append(v)
    if not by_obj:
        return [float("nan"), float("nan")]
    sums = np.array([sum(v) for v in by_obj.values()])
    counts = np.array([len(v) for v in by_obj.values()])
    idx = np.random.default_rng(seed).integers(0, len(sums), size=(draws, len(sums)))
    means = sums[idx].sum(axis=1) / counts[idx].sum(axis=1)
    lo, hi = np.quantile(means, [0.025, 0.975])
    return [float(lo), float(hi)]


def _mean(values) -> float:
    v = list(values)
    return float(np.mean(v)) if v else float("nan")


def _procedural_shapes() -> dict:
    """``{pb id: record}`` of ``assets/splits/procedural_objects.json`` (empty if missing)."""
    from ..assets import asset_dir

    try:
        d = json.loads((asset_dir() / "splits" / "procedural_objects.json").read_text())
        return d["objects"]
    except (OSError, ValueError, KeyError):
        return {}


def _bin(value: float, bins) -> str:
    return next(label for lo, hi, label in bins if lo <= value < hi)


def _invocations(runs: list[dict]) -> list[dict]:
    """The commands that made a run, with their commits and start times (``runs.json``)."""
    return [
        {
            "command": "steingrasp " + " ".join(r.get("argv", [])),
            "commit": r.get("commit"),
            "started": r.get("started"),
        }
        for r in runs
    ]


def summarise_split(shards: list[dict], runs: list[dict], seeds: int | None = None) -> dict:
    """Every figure of the report as a JSON-ready dict (see the module docstring), over the
    first ``seeds`` trials of each group (default: the run's number of seeds)."""
    rates, obj, seeds = complete_rates(shards, seeds)
    methods = sorted(rates, key=lambda m: (m != "naive", m != "as-icp", m))
    groups = sorted(next(iter(rates.values()), {}))
    sources = sorted({source_of(obj[g]) for g in groups})
    out: dict = {
        "groups": len(groups),
        "objects": len({obj[g] for g in groups}),
        "seeds": seeds,
        "commits": sorted({r.get("commit") or "unknown" for r in runs}),
        "dirty": any(r.get("dirty") for r in runs),
        "invocations": _invocations(runs),
        "methods": {},
        "paired": {},
        "reasons": {},
        "shapes": {},
    }
    for m in methods:
        r = rates[m]
        row = {"mean": _mean(r.values()), "ci": cluster_bootstrap(r, obj)}
        for src in sources:
            sub = {g: v for g, v in r.items() if source_of(obj[g]) == src}
            row[src] = {
                "mean": _mean(sub.values()),
                "ci": cluster_bootstrap(sub, obj),
                "groups": len(sub),
            }
        out["methods"][m] = row
    # Paired differences: each method against every method before it (naive, as-icp, ...).
    pairs = [
        (methods[j], methods[i]) for i in range(len(methods)) for j in range(i + 1, len(methods))
    ]
    for a, b in pairs:
        d = {g: rates[a][g] - rates[b][g] for g in groups}
        out["paired"][f"{a} - {b}"] = {"mean": _mean(d.values()), "ci": cluster_bootstrap(d, obj)}
    out["probability"] = _probability_summary(shards, seeds, methods)
    out["categories"] = summarise_categories(rates, obj, methods, cluster_bootstrap)
    # Failures: every executed trial of the finished groups.
    wanted = set(groups)
    for s in shards:
        if s["group_name"] in wanted:
            c = out["reasons"].setdefault(s["method"], {k: 0 for k in REASONS})
            for rec in s["records"][: seeds_needed(s["method"], seeds)]:
                c[rec["reason"]] = c.get(rec["reason"], 0) + 1
    # Shapes of the procedural objects: mean success per bin, and the hardest objects.
    shapes = _procedural_shapes()
    for axis, bins, key in (("height", HEIGHT_BINS, 2), ("footprint", FOOTPRINT_BINS, None)):
        table = collections.defaultdict(lambda: collections.defaultdict(list))
        for g in groups:
            rec = shapes.get(obj[g])
            if rec is None:
                continue
            value = rec["extents_cm"][key] if key is not None else rec["footprint_cm"]
            for m in methods:
                table[_bin(value, bins)][m].append(rates[m][g])
        out["shapes"][axis] = {
            label: {
                "groups": len(table[label][methods[0]]) if table[label] else 0,
                **{m: _mean(table[label][m]) for m in methods},
            }
            for _, _, label in bins
            if label in table
        }
    per_obj = collections.defaultdict(list)
    for g in groups:
        per_obj[obj[g]].append(np.mean([rates[m][g] for m in methods]))
    hardest = sorted(per_obj, key=lambda o: (np.mean(per_obj[o]), o))[:12]
    out["hardest"] = [
        {"object": o, "mean_over_methods": float(np.mean(per_obj[o])), "shape": shapes.get(o)}
        for o in hardest
    ]
    out["never_held"] = sorted(g for g in groups if all(rates[m][g] == 0.0 for m in methods))
    return out


def _probability_summary(shards: list[dict], seeds: int, methods: list[str]) -> dict:
    """Mean success probability per method over the groups every method has scored
    (``steingrasp experiment score``), with the paired difference of each method from naive;
    ``{}`` when the run is not scored."""
    probs, obj, _ = complete_rates(shards, seeds, key="probability")
    if not probs or not any(probs.values()):
        return {}
    settings = {
        ((s.get("probability") or {}).get("trials"), (s.get("probability") or {}).get("seed"))
        for s in shards
        if s.get("probability")
    }
    if len(settings) > 1:  # probabilities of other trial counts or worlds do not average
        raise ValueError(
            f"the run's shards were scored with different (trials, seed): {sorted(settings)}; "
            "score them all again with one setting (steingrasp experiment score --trials N)"
        )
    trials = sorted({t for t, _ in settings})
    groups = sorted(next(iter(probs.values())))
    out = {"groups": len(groups), "trials": trials, "methods": {}, "paired": {}}
    for m in (m for m in methods if m in probs):
        out["methods"][m] = {
            "mean": _mean(probs[m].values()),
            "ci": cluster_bootstrap(probs[m], obj),
        }
    if "naive" in probs:
        for m in out["methods"]:
            if m != "naive":
                d = {g: probs[m][g] - probs["naive"][g] for g in groups}
                out["paired"][f"{m} - naive"] = {
                    "mean": _mean(d.values()),
                    "ci": cluster_bootstrap(d, obj),
                }
    return out


def _fmt(x) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x:.3f}"


def _ci(ci) -> str:
    return "–" if ci is None or not np.all(np.isfinite(ci)) else f"{ci[0]:.3f}–{ci[1]:.3f}"


def render_markdown(s: dict, title: str) -> str:
    """The report's tables as markdown."""
    methods = list(s["methods"])
    lines = _header(s, title)
    lines += _success_table(s, methods)
    lines += _paired_table(s)
    lines += _probability_table(s)
    lines += categories_table(s.get("categories", {}), methods, _fmt, _ci)
    lines += _reasons_table(s, methods)
    lines += _shapes_tables(s, methods)
    lines += _hardest_table(s)
    lines += ["", f"{len(s['never_held'])} groups were never held by any method.", ""]
    return "\n".join(lines)


def _header(s: dict, title: str) -> list[str]:
    """The title, what was run and how (the commits and commands), and the rule."""
    commits = ", ".join(c[:10] for c in s["commits"]) + (
        " (with uncommitted changes)" if s["dirty"] else ""
    )
    return [
        f"# {title}",
        "",
        f"{s['groups']} groups ({s['objects']} objects) that every method finished, "
        f"{s['seeds']} seeds each (the naive grasp is deterministic: one trial per group); "
        f"run by commit {commits}. Intervals: 95 % bootstrap over objects.",
        "",
        "Made by (each line resumes the run; the commit is the checkout's at its start):",
        "",
        "```bash",
        *[
            f"{r['command']}   # {(r['commit'] or 'unknown')[:10]}, {r['started']}"
            for r in s.get("invocations", [])
        ],
        "```",
        "",
        "The rule ([docs/splits.md](../../docs/splits.md)): every choice is made on the "
        "validation split; the test split is run once per released default and its number is "
        "reported as it falls. Nothing was tuned to this table.",
    ]


def _success_table(s: dict, methods: list[str]) -> list[str]:
    """Each method's mean group success with its interval, overall and per source."""
    sources = [k for k in SOURCES if any(k in r for r in s["methods"].values())]
    lines = [
        "",
        "## Mean group success",
        "",
        "| method | all | 95 % | " + " | ".join(f"{k} | 95 %" for k in sources) + " |",
        "|---|---:|---:|" + "---:|---:|" * len(sources),
    ]
    for m in methods:
        r = s["methods"][m]
        cells = " | ".join(f"{_fmt(r[k]['mean'])} | {_ci(r[k]['ci'])}" for k in sources)
        lines.append(f"| {m} | {_fmt(r['mean'])} | {_ci(r['ci'])} | {cells} |")
    return lines


def _probability_table(s: dict) -> list[str]:
    """Mean success probability over perturbed worlds (when the run is scored)."""
    pr = s.get("probability") or {}
    if not pr:
        return []
    trials = "/".join(str(t) for t in pr["trials"])
    lines = [
        "",
        f"## Success probability ({trials} perturbed worlds per grasp)",
        "",
        f"Each recorded top grasp lift-and-shaken in {trials} worlds (object within 1 mm and "
        "1°, friction and mass within ±20 %; `steingrasp experiment score`, "
        f"docs/evaluator.md), over the {pr['groups']} groups every method has scored.",
        "",
        "| method | mean probability | 95 % | − naive | 95 % |",
        "|---|---:|---:|---:|---:|",
    ]
    for m, r in pr["methods"].items():
        d = pr["paired"].get(f"{m} - naive")
        diff = f"{_fmt(d['mean'])} | {_ci(d['ci'])}" if d else "– | –"
        lines.append(f"| {m} | {_fmt(r['mean'])} | {_ci(r['ci'])} | {diff} |")
    return lines


def _paired_table(s: dict) -> list[str]:
    """The paired differences between the methods."""
    lines = [
        "",
        "## Paired differences (per group, same groups)",
        "",
        "| difference | mean | 95 % |",
        "|---|---:|---:|",
    ]
    for k, d in s["paired"].items():
        lines.append(f"| {k} | {d['mean']:+.3f} | {_ci(d['ci'])} |")
    return lines


def _reasons_table(s: dict, methods: list[str]) -> list[str]:
    """Each method's trials by outcome, as shares."""
    shown = shown_reasons(s["reasons"].get(m, {}) for m in methods)
    lines = ["", "## Where each method fails (share of its trials)", ""]
    lines += ["| method | " + " | ".join(shown) + " |", "|---|" + "---:|" * len(shown)]
    for m in methods:
        c = s["reasons"].get(m, {})
        n = max(sum(c.values()), 1)
        lines.append(f"| {m} | " + " | ".join(f"{c.get(k, 0) / n:.0%}" for k in shown) + " |")
    return lines


def _shapes_tables(s: dict, methods: list[str]) -> list[str]:
    """One table per shape axis: each method's mean success on the procedural objects by bin."""
    lines = []
    for axis, table in ((a, t) for a, t in s["shapes"].items() if t):  # no empty tables
        lines += [
            "",
            f"## Procedural objects by {axis}",
            "",
            "| bin | groups | " + " | ".join(methods) + " |",
            "|---|---:|" + "---:|" * len(methods),
        ]
        for label, row in table.items():
            lines.append(
                f"| {label} | {row['groups']} | " + " | ".join(_fmt(row[m]) for m in methods) + " |"
            )
    return lines


def _hardest_table(s: dict) -> list[str]:
    """The hardest objects, with their shapes where known."""
    lines = [
        "",
        "## The hardest objects (mean over methods and views)",
        "",
        "| object | mean | height cm | footprint cm | pieces | mass kg |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for h in s["hardest"]:
        sh = h.get("shape")
        if sh:
            lines.append(
                f"| {h['object']} | {h['mean_over_methods']:.3f} | "
                f"{sh['extents_cm'][2]:.1f} | {sh['footprint_cm']:.1f} | {sh['pieces']} |"
                f" {sh['mass_kg']:.3f} |"
            )
        else:
            lines.append(f"| {h['object']} | {h['mean_over_methods']:.3f} | – | – | – | – |")
    return lines


def plot_split(s: dict, path: Path) -> Path:
    """Bar chart of each method's mean with its interval, per source."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    methods = list(s["methods"])
    keys = ["all"] + [k for k in ("procedural", "ycb") if k in s["methods"][methods[0]]]
    fig = Figure(figsize=(7, 3.6), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    width = 0.8 / len(methods)
    colors = method_colors(methods)
    for i, m in enumerate(methods):
        r = s["methods"][m]
        vals = [r["mean"] if k == "all" else r[k]["mean"] for k in keys]
        cis = [r["ci"] if k == "all" else r[k]["ci"] for k in keys]
        x = np.arange(len(keys)) + (i - (len(methods) - 1) / 2) * width
        err = np.array([[v - c[0], c[1] - v] for v, c in zip(vals, cis, strict=True)]).T
        ax.bar(x, vals, width, yerr=err, capsize=3, label=m, color=colors[m])
    ax.set_xticks(np.arange(len(keys)), keys)
    ax.set_ylabel("mean group success")
    ax.set_ylim(0, 1)
    legend_outside(ax, fontsize=8)
    fig.savefig(path, dpi=120)
    return path


def _run_notes(run_dir: Path) -> str:
    """The run folder's ``NOTES.md`` (what the shards cannot say: a method re-run, a record
    replaced, and why) as a section of the report; empty without one."""
    path = run_dir / "NOTES.md"
    if not path.is_file():
        return ""
    return "## Notes on this run\n\n" + path.read_text().strip() + "\n\n"


def _failure_gallery(folder: Path) -> str:
    """A section with the contact sheets of ``scripts/render_failures.py`` in
    ``folder/failures`` (empty when there are none)."""
    records = []
    for path in sorted((folder / "failures").glob("*__failures.json")):
        method = path.name[: -len("__failures.json")]
        try:
            records += [(method, r) for r in json.loads(path.read_text())]
        except (OSError, ValueError):
            continue
    if not records:
        return ""
    lines = [
        "## Typical failures",
        "",
        "One trial per method and failure reason, the first of that reason in a seeded "
        "shuffle of the method's trials (`scripts/render_failures.py`), replayed in MuJoCo "
        "with the object half transparent. Frames: the pre-grasp, the grasp pose (where "
        "the penetration is checked), then each phase reached.",
        "",
    ]
    for method, r in records:
        lines += [
            f"**{method}**, {r['reason']} ({r['group']}, seed {r['seed']})",
            "",
            f"![{method} {r['reason']}](failures/{r['png']})",
            "",
        ]
    return "\n".join(lines)


def is_split_run(run_dir) -> bool:
    """Whether a run's shards are of a split's validation or test groups (the frozen split's,
    the household split's or its supplements' ``household-validation-extra[2]``)."""
    shards, _ = load_run(run_dir)
    household = ("validation", "validation-extra", "validation-extra2", "test")
    held_out = {"validation", "test", *(f"household-{part}" for part in household)}
    return any(s.get("split") in held_out for s in shards)


def build_split_report(
    run_dir,
    out_dir=None,
    title: str = "Test split report",
    seeds: int | None = None,
    methods=None,
) -> dict:
    """Writes ``split_report.json``, ``README.md`` and ``success.png`` into ``out_dir`` (default:
    the run folder) over the first ``seeds`` trials of each group (default: all the run asked
    for) of ``methods`` (default: all); returns the summary. ValueError if the run has no
    readable shard (of those methods)."""
    shards, runs = load_run(run_dir)
    if methods:
        shards = [s for s in shards if s["method"] in set(methods)]
    if not shards:
        raise ValueError(f"{run_dir}: no experiment shards" + (f" of {methods}" if methods else ""))
    s = summarise_split(shards, runs, seeds)
    out = Path(out_dir or run_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "split_report.json").write_text(json.dumps(s, indent=1) + "\n")
    text = render_markdown(s, title) + _run_notes(Path(run_dir)) + _failure_gallery(out)
    (out / "README.md").write_text(text)
    if s["groups"]:
        plot_split(s, out / "success.png")
    return s
