"""Paper Fig. 8: normal force error against time, 0-2 s (H∞ emphasised, PD and H2 for reference).

ω0 = 400 rad/s, τ_m = 1/400 s (``[time_response]`` of the config).
Usage: ``python experiments/fig08_force_error_time.py [--out DIR]``.
"""

from rtverify.report import figure_force_error_time, save_figure
from rtverify.report._experiments import parse_args
from rtverify.pipeline import time_response_specs
from rtverify.study import time_response


def main(argv=None):
    a = parse_args(__doc__, argv)
    tr = a.config.time_response
    resps = time_response(time_response_specs(a.config), record_stride=tr["record_stride"],
                          cache_dir=a.cache)
    for p in save_figure(figure_force_error_time(resps), a.figures / "fig08_force_error_time"):
        print(p)


if __name__ == "__main__":
    main()
