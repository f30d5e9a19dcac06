"""Learning curves from `sumo-gail train` logs of the adversarial trainer.

    python3 docs/plot_training.py OUT.png PHASE1/train_log.csv [PHASE2/train_log.csv ...]

Several logs (the phases of one run, each resumed from the one before) are
drawn one after the other, a dotted line where a phase starts. Thin lines are
the iterations, thick ones a 25-iteration moving average. Needs matplotlib
(pip install matplotlib); sumo-gail itself does not.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

WINDOW = 25


def moving_average(values):
    out = []
    for i in range(len(values)):
        part = values[max(0, i - WINDOW + 1):i + 1]
        out.append(sum(part) / len(part))
    return out


def main(out_path, log_paths):
    rows, starts = [], []
    for path in log_paths:
        with open(path) as f:
            phase = list(csv.DictReader(f))
        if phase:
            starts.append(int(phase[0]["iteration"]))
        rows.extend(phase)
    it = [int(r["iteration"]) for r in rows]

    def col(name):
        return [float(r[name]) for r in rows]

    def curve(axis, name, label=None, color=None):
        values = col(name)
        line = axis.plot(it, values, linewidth=0.5, alpha=0.4, color=color)[0]
        axis.plot(it, moving_average(values), linewidth=1.8, color=line.get_color(), label=label)

    fig, ax = plt.subplots(2, 3, figsize=(14, 7.5))
    curve(ax[0, 0], "mean_reward")
    ax[0, 0].set_title("mean reward (critic, normalised, minus RAIL penalty)")
    curve(ax[0, 1], "collision_rate", "collision")
    curve(ax[0, 1], "off_road_rate", "off road")
    curve(ax[0, 1], "hard_brake_rate", "hard brake")
    ax[0, 1].set_title("event rates per (vehicle, step)")
    ax[0, 1].legend()
    curve(ax[0, 2], "position_error")
    ax[0, 2].set_title("mean distance to the log (m)")
    curve(ax[1, 0], "critic_loss")
    ax[1, 0].set_title("critic loss (WGAN-GP)")
    curve(ax[1, 1], "kl", color="tab:red")
    ax[1, 1].set_title("TRPO step KL")
    ax[1, 2].plot(it, col("agents"), label="agents per scene")
    ax[1, 2].plot(it, [s / 1000 for s in col("samples")], label="agent-steps per iteration (thousands)")
    seconds = [float(r["rollout_s"]) + float(r["critic_s"]) + float(r["policy_s"]) for r in rows]
    ax[1, 2].plot(it, moving_average(seconds), label="seconds per iteration")
    ax[1, 2].set_title("schedule")
    ax[1, 2].legend()
    for a in ax.flat:
        a.set_xlabel("iteration")
        for s in starts[1:]:
            a.axvline(s, linestyle=":", color="grey")
    fig.suptitle("PS-GAIL + RAIL on generated US-101 data (not real NGSIM)")
    fig.tight_layout()
    fig.savefig(out_path, dpi=100)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
