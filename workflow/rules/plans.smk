# Planning family: every raw/<p>/plan.yaml is planned (docs/planning.md): where the free
# observers should stand and the predicted 95 % ellipse, under reports/plans/<p>/. An
# invalid plan.yaml fails its plan alone: its outputs are failure records naming the key.
PLAN_REPORTS = f"{REPORTS}/plans"


rule plan:
    input:
        f"{RAW}/{{plan}}/plan.yaml",
    output:
        **with_record(csv=f"{PLAN_REPORTS}/{{plan}}/placements.csv"),
        map=f"{PLAN_REPORTS}/{{plan}}/map.png",
        geojson=f"{PLAN_REPORTS}/{{plan}}/plan.geojson",
        html=f"{PLAN_REPORTS}/{{plan}}/placements.html",
    log:
        f"{INTER}/logs/plans/{{plan}}.log",
    threads: 1
    resources:
        mem_mb=800,
        runtime=5,
    params:
        error=lambda w: PLANS[w.plan].error,
        spec=lambda w: PLANS[w.plan].spec,
        planning=config["planning"],
        metrics=config["metrics"],
        intersection=config["intersection"],
        code=code_of("sightline.adapters.plans:run_plan"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


TARGETS.append(lambda: dag.plan_targets(PLANS, PLAN_REPORTS, SESSION_ID))
