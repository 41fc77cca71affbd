# Benchmarks: the fusion methods (and peer libraries, when installed) against BROAD's
# optical ground truth, over every .mat trial in benchmarks.broad_dir.
from pathlib import Path

BROAD_TRIALS = sorted(
    str(p) for p in Path(config["benchmarks"]["broad_dir"]).glob("*.mat")
)
BENCH_REPORTS = f"{REPORTS}/benchmarks"


rule broad_benchmark:
    input:
        trials=BROAD_TRIALS,
    output:
        **with_record(csv=f"{BENCH_REPORTS}/broad.csv"),
        html=f"{BENCH_REPORTS}/broad.html",
        png=f"{BENCH_REPORTS}/broad.png",
    log:
        f"{INTER}/logs/benchmarks/broad.log",
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    params:
        benchmarks=config["benchmarks"],
        fusion=config["fusion"],
        calibration=config["calibration"],
        code=code_of("sightline.adapters.benchmarks:run"),
    run:
        run_stage(rule, input, output, params, wildcards, log)


if BROAD_TRIALS:
    TARGETS.append(f"{BENCH_REPORTS}/broad.csv")
