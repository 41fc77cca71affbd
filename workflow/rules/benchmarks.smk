# Benchmarks: the fusion methods (and peer libraries, when installed) against optical ground
# truth: BROAD (every .mat trial in benchmarks.broad_dir) and real smartphones (every trial of
# the upstream checkout in benchmarks.phone_dir).
from pathlib import Path

# light at parse time: the trial layout is read with the standard library only
from sightline.benchmarks.phone_layout import trial_inputs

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
        mem_mb=1500,
        runtime=60,
    params:
        benchmarks=config["benchmarks"],
        fusion=config["fusion"],
        calibration=config["calibration"],
        code=code_of("sightline.adapters.benchmarks:run"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


if BROAD_TRIALS:
    TARGETS.append(f"{BENCH_REPORTS}/broad.csv")


PHONE_DIR = Path(config["benchmarks"]["phone_dir"])
# every file the phone benchmark reads (standard-library listing; none without the folder)
PHONE_FILES = trial_inputs(PHONE_DIR) if PHONE_DIR.is_dir() else []


rule phone_benchmark:
    input:
        trials=PHONE_FILES,
    output:
        **with_record(csv=f"{BENCH_REPORTS}/phone.csv"),
        html=f"{BENCH_REPORTS}/phone.html",
        png=f"{BENCH_REPORTS}/phone.png",
    log:
        f"{INTER}/logs/benchmarks/phone.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    params:
        benchmarks=config["benchmarks"],
        fusion=config["fusion"],
        calibration=config["calibration"],
        uncertainty=config["metrics"]["uncertainty"],
        code=code_of("sightline.adapters.benchmarks:run_phone"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


if PHONE_FILES:
    TARGETS.append(f"{BENCH_REPORTS}/phone.csv")
