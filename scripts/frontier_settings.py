"""The frontier explorer's settings file (src/plan/frontier_settings.h, docs/formats.md) and
the rule that chooses them on val (scripts/tune-frontier)."""
import json
import struct

FORMAT = "aos-frontier"
FORMAT_VERSION = 1

# FrontierOptions' defaults (src/plan/frontier_policy.h), in the file's order.
DEFAULTS = {
    "cell_m": 0.1, "map_cells": 256, "pixel_stride": 4, "floor_m": 0.05, "obstacle_top_m": 1.8,
    "body_margin_m": 0.0, "frontier_view_m": 2.0, "max_expansions": 6000, "report_confidence": 0.15,
    "view_min_m": 1.0, "view_max_m": 2.0, "patience_steps": 3,
}
FLOAT32 = {"report_confidence"}  # a float in FrontierOptions: written as the C++ writes a float


def float32_text(x):
    """What model_json::floats writes for float(x): 9 significant digits of the float32."""
    return float("%.9g" % struct.unpack("f", struct.pack("f", x))[0])


def fnv1a_64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h ^= b
        h = (h * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def settings_text(options, world, chosen_on):
    """The file's text; its checksum is the C++ reader's (FNV-1a 64 of the compact dump
    without the checksum). ASCII only, so that both dumps agree byte for byte."""
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise ValueError("unknown frontier options: " + ", ".join(sorted(unknown)))
    if not chosen_on.isascii():
        raise ValueError("chosen_on must be ASCII")
    merged = {k: options.get(k, v) for k, v in DEFAULTS.items()}
    for k in FLOAT32:
        merged[k] = float32_text(merged[k])
    for k, v in DEFAULTS.items():
        merged[k] = float(merged[k]) if isinstance(v, float) else int(merged[k])
    body = {"format": FORMAT, "format_version": FORMAT_VERSION, "world": int(world), "chosen_on": chosen_on,
            "options": merged}
    compact = json.dumps(body, separators=(",", ":"), ensure_ascii=True)
    body["checksum"] = "%016x" % fnv1a_64(compact.encode("ascii"))
    return json.dumps(body, indent=1) + "\n"


def mean_recall(report):
    """The mean of R@10, R@20 and R@30 of an aos_eval report: the rule world 1's settings
    were chosen by (docs/baselines.md)."""
    return sum(report["metrics"][t]["all"]["R"] for t in ("10", "20", "30")) / 3.0


def choose(points):
    """points: [(options, report)] in grid order; the best mean recall, the first on a tie."""
    best = None
    for k, (options, report) in enumerate(points):
        if best is None or mean_recall(report) > mean_recall(points[best][1]):
            best = k
    return best


def label(options):
    return "report %g, view %g-%g m" % (options["report_confidence"], options["view_min_m"], options["view_max_m"])


def chosen_on_text(benchmark_hash, world, points, best):
    """The settings file's "chosen_on": the benchmark, every grid point's R@10 / R@20 /
    R@30 on val, and which was kept."""
    def recalls(r):
        return " / ".join("%.2f" % r["metrics"][t]["all"]["R"] for t in ("10", "20", "30"))
    head = "val of the benchmark %s (world %d, %d episodes), R@10 / R@20 / R@30: " % (
        benchmark_hash, world, points[0][1]["episodes"])
    return head + "; ".join("%s: %s%s" % (label(o), recalls(r), " (kept: the best mean)" if k == best else "")
                            for k, (o, r) in enumerate(points))
