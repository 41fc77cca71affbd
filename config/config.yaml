# Sightline configuration. Every tunable of the pipeline lives here, with its unit.
# Validated against workflow/schemas/config.schema.yaml when the DAG is built.
# A session may override any section in its session.yaml under `params:` (same names).

paths:
  raw_dir: raw                    # folder of session folders (each with a session.yaml)
  intermediate_dir: intermediate  # stage artifacts (Parquet/JSON), per session
  reports_dir: reports            # CSV + HTML + PNG reports, index.html
  paper_values: data/paper_values.yaml  # the reference report's numbers, transcribed as data

zero_error:
  scenarios_file: data/zero_error_scenarios.yaml  # 2-D (Appendix A) and 3-D (Fig. 4-20..4-23) scenario tables
  max_error_2d_m: 1.0e-9          # acceptance bound on the 2-D zero-error intersection error, m
