"""Plans of field tests: where the observers should stand, and how good the answer will be
(docs/planning.md).

* :mod:`sightline.plans.geometry`: a plan in the local ENU frame of its target;
* :mod:`sightline.plans.predict`: the predicted 95 % ellipse of a placement, through the
  session's own error model (:func:`sightline.field.estimate.mean_ellipse`);
* :mod:`sightline.plans.search`: the grid search with refinement and coordinate descent.

Discovery of ``raw/<name>/plan.yaml`` lives with session discovery
(:func:`sightline.sessions.discovery.discover_plans`): it runs at parse time and is light.
"""
