#!/usr/bin/python3
"""Tables and the scaling plot of BENCHMARKS.md from stance_bench's JSON output.

Usage:
  build/benchmarks/stance_bench --benchmark_format=json --benchmark_repetitions=5 \
      --benchmark_report_aggregates_only=true > bench.json
  python3 scripts/plot_benchmarks.py bench.json [--png benchmarks/scaling.png]

Prints Markdown tables of the medians (µs), the ratio of BM_SimbodyIaaFrame to BM_IaaFrame and to
BM_IaaFrameWithQdd, and the fraction of the GEMM flop rate reached by the frames; writes a log-log
plot of the frame time against bodies (chains, trees), contributors and contacts.
"""
import argparse
import json
import sys

UNIT = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}


def medians(path):
    with open(path) as f:
        data = json.load(f)
    out = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        entry = dict(b)
        # CPU time for one-thread benchmarks (less disturbed by other load on a shared machine), wall
        # time for those that time several threads (UseRealTime).
        key = "real_time" if "real_time" in name else "cpu_time"
        entry["us"] = b[key] * UNIT[b.get("time_unit", "ns")]
        out[name] = entry
    return data.get("context", {}), out


def table(rows, header):
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print()


def fmt(us):
    return f"{us:,.2f}" if us < 100 else f"{us:,.0f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json")
    ap.add_argument("--png", default=None)
    args = ap.parse_args()
    context, m = medians(args.json)

    peak = max((b.get("flop_rate", 0.0) for n, b in m.items() if n.startswith("BM_EigenGemm")), default=0.0)
    simbody = m.get("BM_SimbodyIaaFrame")
    rows = []
    for name in ["BM_IaaFrame", "BM_IaaFrameWithQdd", "BM_SimbodyIaaFrame"]:
        if name not in m:
            continue
        b = m[name]
        ratio = f"{simbody['us'] / b['us']:,.0f}×" if simbody and name != "BM_SimbodyIaaFrame" else "1×" if simbody else "–"
        frac = f"{b['flop_rate'] / peak:.1%}" if "flop_rate" in b and peak else "–"
        gflops = f"{b['flop_rate'] / 1e9:.2f}" if "flop_rate" in b else "–"
        rows.append([name, fmt(b["us"]), ratio, gflops, frac])
    table(rows, ["benchmark", "median µs", "Simbody / this", "GFLOP/s", "of GEMM peak"])
    if "BM_IaaFrame" in m and "BM_IaaFrameWithQdd" in m:
        print(f"WithQdd / IaaFrame = {m['BM_IaaFrameWithQdd']['us'] / m['BM_IaaFrame']['us']:.2f}\n")
    t1, t2 = m.get("BM_IaaTrial/threads:1/real_time"), m.get("BM_IaaTrial/threads:2/real_time")
    if t1 and t2:
        print(f"BM_IaaTrial: 1 thread {fmt(t1['us'])} µs, 2 threads {fmt(t2['us'])} µs, speed-up {t1['us'] / t2['us']:.2f}× "
              f"({int(t1.get('frames', 0))} frames)\n")
    print(f"GEMM peak (best of BM_EigenGemm): {peak / 1e9:.2f} GFLOP/s\n")

    rows = [[n, fmt(b["us"])] for n, b in m.items() if not n.startswith(("BM_ChainIaa", "BM_TreeIaa", "BM_IaaFrameContributors"))]
    table(rows, ["benchmark", "median µs"])

    def series(prefix, key):
        pts = []
        for n, b in m.items():
            if n.startswith(prefix + "/"):
                pts.append((float(n.split(":")[-1].split("/")[0]), b["us"]))
        return sorted(pts)

    scal = [("BM_ChainIaaFrame", "bodies"), ("BM_TreeIaaFrame", "bodies"), ("BM_IaaFrameContributors", "k"),
            ("BM_IaaFrameContacts", "contacts")]
    for prefix, key in scal:
        pts = series(prefix, key)
        if pts:
            extra = {"BM_ChainIaaFrame": "nv", "BM_TreeIaaFrame": "nv"}.get(prefix)
            rows = []
            for n, b in sorted(((n, b) for n, b in m.items() if n.startswith(prefix + "/")),
                               key=lambda nb: float(nb[0].split(":")[-1])):
                size = b.get(extra, 0) if extra else b.get("contacts", b.get("contributors", 0))
                rows.append([n, str(int(size)), fmt(b["us"]),
                             f"{b['flop_rate'] / peak:.1%}" if "flop_rate" in b and peak else "–"])
            table(rows, ["benchmark", extra or "size", "median µs", "of GEMM peak"])

    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
        ax = axes[0]
        for prefix, label in [("BM_ChainIaaFrame", "chain"), ("BM_TreeIaaFrame", "binary tree")]:
            pts = [(b["nv"], b["us"]) for n, b in m.items() if n.startswith(prefix + "/")]
            pts.sort()
            if pts:
                ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=label)
        if ax.lines:
            x0, y0 = ax.lines[0].get_data()
            ax.loglog(x0, y0[0] * (x0 / x0[0]), "k:", label="∝ n")
            ax.loglog(x0, y0[0] * (x0 / x0[0]) ** 3, "k--", label="∝ n³")
        ax.set_xlabel("degrees of freedom n")
        ax.set_ylabel("frame time (µs)")
        ax.set_title("λ path, 124 contributors, one Rolling contact")
        ax.legend()
        ax = axes[1]
        pts = series("BM_IaaFrameContributors", "k")
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label="running model, 37 dof")
            ax.loglog([p[0] for p in pts], [pts[-1][1] * p[0] / pts[-1][0] for p in pts], "k:", label="∝ k")
        ax.set_xlabel("contributors k")
        ax.set_ylabel("frame time (µs)")
        ax.set_title("contributors (λ path)")
        ax.legend()
        ax = axes[2]
        pts = series("BM_IaaFrameContacts", "contacts")
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label="Rolling contacts, all rows on")
        ax.set_xlabel("contacts")
        ax.set_ylabel("frame time (µs)")
        ax.set_title("contacts (λ path, 124 contributors)")
        ax.legend()
        host = context.get("host_name", "")
        fig.suptitle(f"stance_bench medians ({context.get('date', '')[:10]}, {host}, shared 2-core machine)")
        fig.tight_layout()
        fig.savefig(args.png, dpi=110)
        print(f"wrote {args.png}", file=sys.stderr)


if __name__ == "__main__":
    main()
