"""Writes crates/tactus-learn/tests/fixtures/svc_rbf.json: scikit-learn's SVC (LIBSVM's C-SVC)
on a small seeded data set, for tests/parity_svm.rs.

Data: 80 training and 40 test rows of 5 features, z-scored with the training rows' mean and
standard deviation as the stability baselines do; a row is class 1 when a curved boundary
(a quadratic in the first two features plus a weaker third) says so, with 10% of the training
labels flipped so that the soft margin matters. Three settings (C, gamma), from a wide
smooth kernel with a small C to a narrow one with a large C, each with LIBSVM's default
tolerance (1e-3), and the middle one again at 1e-10; shrinking on. Each records the decision values and predicted classes of the
test rows and of the training rows, and the number of support vectors.

    python3 -m venv /tmp/svmvenv && /tmp/svmvenv/bin/pip install scikit-learn==1.9.1 numpy==2.4.6
    /tmp/svmvenv/bin/python bench/peers/sklearn_svc_fixture.py
"""
import json
import os
from importlib.metadata import version

import numpy as np
from sklearn.svm import SVC

N_TRAIN, N_TEST, D = 80, 40, 5
# (C, gamma, tol): LIBSVM's default tolerance, and once a tight one, at which both solvers end
# at the same optimum rather than at two points within the default stopping gap.
SETTINGS = [(0.5, 0.05, 1e-3), (1.0, 0.2, 1e-3), (20.0, 1.0, 1e-3), (1.0, 0.2, 1e-10)]
SEED = 20261218


def make(rng, n):
    x = rng.normal(size=(n, D))
    score = x[:, 0] ** 2 + 0.8 * x[:, 1] - 0.5 * x[:, 2] - 1.0
    return x, (score > 0).astype(int)


def main():
    rng = np.random.default_rng(SEED)
    x_train, y_train = make(rng, N_TRAIN)
    flip = rng.choice(N_TRAIN, size=N_TRAIN // 10, replace=False)
    y_train[flip] = 1 - y_train[flip]
    x_test, y_test = make(rng, N_TEST)
    mean, std = x_train.mean(axis=0), x_train.std(axis=0)
    x_train = (x_train - mean) / std
    x_test = (x_test - mean) / std
    runs = []
    for c, gamma, tol in SETTINGS:
        svc = SVC(C=c, kernel="rbf", gamma=gamma, tol=tol, shrinking=True).fit(x_train, y_train)
        runs.append(
            {
                "c": c,
                "gamma": gamma,
                "tol": tol,
                "n_support": int(svc.support_.size),
                "train_decision": svc.decision_function(x_train).tolist(),
                "train_predicted": svc.predict(x_train).tolist(),
                "test_decision": svc.decision_function(x_test).tolist(),
                "test_predicted": svc.predict(x_test).tolist(),
            }
        )
    out = {
        "sklearn_version": version("scikit-learn"),
        "seed": SEED,
        "x_train": x_train.tolist(),
        "y_train": y_train.tolist(),
        "x_test": x_test.tolist(),
        "y_test": y_test.tolist(),
        "runs": runs,
    }
    path = os.path.join(
        os.path.dirname(os.path.abspath(__file__)),
        "..", "..", "crates", "tactus-learn", "tests", "fixtures", "svc_rbf.json",
    )
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    for r in runs:
        print(f"C = {r['c']}, gamma = {r['gamma']}, tol = {r['tol']}: {r['n_support']} support vectors")


if __name__ == "__main__":
    main()
