# Prose of the validation report (validation.json and reports/sessions/<s>/validation_<o>.html),
# read by sightline.report.prose.prose("validation", key, ...).

# validation.json "nan_policy" (the page's time note ends with it, followed by a full stop)
nan_policy: >-
  NaN rows are kept in validated/ and counted here; the calibrate stage replaces each NaN
  with the last valid value (report Section 4.1)

page:
  title: "Validation: session {session}, observer {observer}"
  verdict: "<b>{source}</b> ({format}, {kind}): {verdict}."
  usable: usable
  not_usable: NOT usable
  problem: "Problem: {text}"
  warning: "Warning: {text}"
  # {time[...]}, {gps[...]}, {nan_policy}: fields of validation.json; {window}: time.window_s
  time: >-
    Time base {time[base]} ({time[unit_s]} s per unit); t_s = 0 at raw stamp {time[t0_raw]};
    window_s {window}; log spans {time[log_span_s][0]:.3f} .. {time[log_span_s][1]:.3f} s.
    GPS fixes: {gps[fixes]} ({gps[by_provider]}). {nan_policy}.
  whole_log: whole log
  tables:
    streams:
      title: Streams
      subtitle: rows, rate, span, NaN, gaps
    rejections:
      title: Dropped and repaired rows by reason
    clock:
      title: Clock agreement between streams
