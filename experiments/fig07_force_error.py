"""Paper Fig. 7: normal force error over 1-2 s as radial lines on the circle (100 N = radius).

H∞ controller at ω0 = 400 rad/s, τ_m = 1/400 s (first controller of ``[time_response]``).
Usage: ``python experiments/fig07_force_error.py [--out DIR]``.
"""

from rtverify.report import figure_force_error_circle, save_figure
from rtverify.report._experiments import parse_args
from rtverify.pipeline import time_response_specs
from rtverify.study import time_response


def main(argv=None):
    a = parse_args(__doc__, argv)
    tr = a.config.time_response
    resps = time_response(time_response_specs(a.config)[:1], record_stride=tr["record_stride"],
                          cache_dir=a.cache)
    for p in save_figure(figure_force_error_circle(resps[0]), a.figures / "fig07_force_error"):
        print(p)


if __name__ == "__main__":
    main()
