"""Learning curves from a `sumo-gail train` log of the adversarial trainer.

    python3 docs/plot_training.py DIR/train_log.csv docs/rail_learning_curves.png

Needs matplotlib (pip install matplotlib); sumo-gail itself does not.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(log_path, out_path):
    with open(log_path) as f:
        rows = list(csv.DictReader(f))
    it = [int(r["iteration"]) for r in rows]
    col = lambda name: [float(r[name]) for r in rows]  # noqa: E731
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    ax[0, 0].plot(it, col("mean_reward"))
    ax[0, 0].set_title("mean reward (critic, normalised, minus RAIL penalty)")
    ax[0, 1].plot(it, col("collision_rate"), label="collision")
    ax[0, 1].plot(it, col("off_road_rate"), label="off road")
    ax[0, 1].plot(it, col("hard_brake_rate"), label="hard brake")
    ax[0, 1].set_title("event rates per (vehicle, step)")
    ax[0, 1].legend()
    ax[1, 0].plot(it, col("position_error"))
    ax[1, 0].set_title("mean distance to the log (m)")
    ax[1, 1].plot(it, col("critic_loss"), label="critic loss")
    ax2 = ax[1, 1].twinx()
    ax2.plot(it, col("kl"), color="tab:red", label="KL")
    ax[1, 1].set_title("critic loss (blue) and TRPO KL (red)")
    for a in ax.flat:
        a.set_xlabel("iteration")
    fig.suptitle("RAIL (PS-GAIL + reward augmentation) on generated US-101 data (not real NGSIM)")
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
