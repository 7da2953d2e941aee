"""How much do the array features know? Trained models on the rows `array_dump.rs` writes.

Fits on `DIR/train.csv` (seed `sim_study::array::seeds::DUMP_TRAIN`) and scores on
`DIR/validation.csv` (`DUMP_VALIDATION`), never on a test seed:

- a kNN on the shipped per-kind weights (`DIR/weights.csv`, masked distance as the core's),
  with a library of 400 per label (the shipped size) and of every training row;
- softmax (logistic) regression, an MLP and histogram gradient boosting,

each on (a) the 48 shipped features, (b) those plus the raw complex amplitudes of harmonics 1-3
of every slot referred to the lead's fundamental, (c) those same amplitudes as `ln|z|` and the
unit phase. It prints the accuracy before rejection, the most answers at >= 98% right when the
most confident are answered, both by h and matched-filter SNR bin, the best model's confusion
matrix and learning curve, and how far each harmonic of the lead stands above the floor.
Result: docs/results.md, Array classifier, "What the features know".

    pip install scikit-learn numpy pandas
    python3 sim-study/studies/array_models.py [DIR [TRAIN_PER_LABEL]] [--quick] [--focus] [--trees]

(d) and (e), when the dump has them: the lead's amplitudes at `m f0 / 4` and its block
spectrum. The table's models learn from the first TRAIN_PER_LABEL (2000) rows per label; the
learning curve goes on to all the dump has (at most 4000). `--focus`: only the MLP and boosting,
on (a), (d) and (e). `--trees`: only boosting on (a), a few settings against their size.
"""

import sys
import time

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.neural_network import MLPClassifier
from sklearn.preprocessing import StandardScaler

LABELS = ["vK", "rvK", "E1", "O1", "O2"]
TARGET_ACCURACY = 0.98
H_BINS = [(0.1, 0.4), (0.4, 0.7), (0.7, 1.0)]
SNR_BINS = [(-np.inf, 30.0), (30.0, 40.0), (40.0, np.inf)]
# The shipped library's size per label (1818 entries of 400 draws per label).
SHIPPED_PER_LABEL = 400
# The Hann-weighted demodulator's noise amplitude per unit floor sigma: E|a|^2 = 6 sigma^2 / 4096
# for white noise of 4096 samples averaged in blocks of 8 (512 blocks).
NOISE_AMPLITUDE_PER_SIGMA = np.sqrt(6.0 / 4096.0)


def load(directory):
    train = pd.read_csv(f"{directory}/train.csv")
    validation = pd.read_csv(f"{directory}/validation.csv")
    weights = pd.read_csv(f"{directory}/weights.csv")
    return train, validation, weights


def inputs(df, features):
    """The input sets: name -> (matrix with NaN where a feature is invalid)."""
    x = df[features].to_numpy(float)
    valid = df[[f"valid_{f}" for f in features]].to_numpy(bool)
    x = np.where(valid, x, np.nan)
    z = sorted(c for c in df.columns if c.startswith("z") and "_re_" in c)
    re = df[z].to_numpy(float)
    im = df[[c.replace("_re_", "_im_") for c in z]].to_numpy(float)
    raw = np.hstack([re, im])
    mod = np.hypot(re, im)
    safe = np.where(mod > 0, mod, 1.0)
    polar = np.hstack([np.log(np.maximum(mod, 1e-9)), re / safe, im / safe])
    sets = {
        "a: 48 shipped": x,
        "b: + raw harmonics": np.hstack([x, raw]),
        "c: + ln|z|, phase": np.hstack([x, polar]),
    }
    grid = [c for c in df.columns if c.startswith("grid_")]
    spec = [c for c in df.columns if c.startswith("spec_")]
    if grid:
        sets["d: + lead grid m f0/4"] = np.hstack([x, df[grid].to_numpy(float)])
    if spec:
        sets["e: + lead spectrum"] = np.hstack([x, df[spec].to_numpy(float)])
    return sets


def impute(train, other):
    """NaN -> the training column mean, plus one indicator of a failed lead fit (column 0)."""
    mean = np.nanmean(train, axis=0)
    mean = np.where(np.isfinite(mean), mean, 0.0)

    def fill(x):
        flag = np.isnan(x[:, :1]).astype(float)
        return np.hstack([np.where(np.isnan(x), mean, x), flag])

    return fill(train), fill(other)


def coverage_at(confidence, right, target=TARGET_ACCURACY):
    """The largest fraction answered, the most confident first, that is >= target right; and
    the confidence threshold that gives it (inf: none)."""
    order = np.argsort(-confidence, kind="stable")
    hits = np.cumsum(right[order])
    n = np.arange(1, len(order) + 1)
    ok = np.nonzero(hits >= target * n)[0]
    if len(ok) == 0:
        return 0.0, np.inf
    k = ok[-1]
    return (k + 1) / len(order), confidence[order[k]]


def knn(train_x, train_y, query_x, weights, k):
    """The core's kNN: standardized by the library's std times the kind's weight, distance
    over the query's valid features only; votes/k then the nearest distance as confidence."""
    std = train_x.std(axis=0)
    scale = np.where(std > 1e-12, weights / np.where(std > 1e-12, std, 1.0), 1.0)
    centre = train_x.mean(axis=0)
    lib = (train_x - centre) * scale
    q = (query_x - centre) * scale
    mask = ~np.isnan(q)
    q = np.where(mask, q, 0.0)
    pred = np.empty(len(q), dtype=object)
    conf = np.empty(len(q))
    for s in range(0, len(q), 256):
        qq, mm = q[s : s + 256], mask[s : s + 256]
        # |m (q - l)|^2 = sum m q^2 - 2 (m q) l + m l^2
        d = (
            (qq**2).sum(1)[:, None]
            - 2 * qq @ lib.T
            + mm.astype(float) @ (lib**2).T
        )
        idx = np.argpartition(d, k, axis=1)[:, :k]
        for r, row in enumerate(idx):
            labels, counts = np.unique(train_y[row], return_counts=True)
            best = labels[np.argmax(counts)]
            pred[s + r] = best
            near = np.sqrt(max(d[r, row].min(), 0.0))
            conf[s + r] = counts.max() / k - 1e-3 * near
    return pred, conf


def models(quick):
    it = 150 if quick else 400
    return {
        "softmax": lambda: LogisticRegression(C=1.0, max_iter=2000),
        "MLP 64-64": lambda: MLPClassifier(
            hidden_layer_sizes=(64, 64),
            alpha=1e-3,
            max_iter=it,
            early_stopping=True,
            random_state=0,
        ),
        "boosting": lambda: HistGradientBoostingClassifier(
            max_iter=it, learning_rate=0.1, early_stopping=True, random_state=0
        ),
    }


def fit_score(make, xtr, ytr, xva):
    scaler = StandardScaler().fit(xtr)
    m = make().fit(scaler.transform(xtr), ytr)
    p = m.predict_proba(scaler.transform(xva))
    print(f"  size: {size(m)}", file=sys.stderr)
    return m.classes_[p.argmax(1)], p.max(1)


def size(m):
    """What the model would cost on the MCU: weights, or tree nodes."""
    if hasattr(m, "coefs_"):
        n = sum(w.size for w in m.coefs_) + sum(b.size for b in m.intercepts_)
        return f"{n} weights"
    if hasattr(m, "_predictors"):
        nodes = sum(len(t.nodes) for it in m._predictors for t in it)
        return f"{m.n_iter_} iterations x {len(m._predictors[0])} trees, {nodes} nodes"
    if hasattr(m, "coef_"):
        return f"{m.coef_.size + m.intercept_.size} weights"
    return "?"


def bins(va):
    h = va["h"].to_numpy()
    snr = va["mf_snr_db"].to_numpy()
    out = [("all", np.ones(len(va), bool))]
    out += [(f"h {lo}-{hi}", (h >= lo) & (h < hi)) for lo, hi in H_BINS]
    out += [(f"SNR {lo:g}-{hi:g}", (snr >= lo) & (snr < hi)) for lo, hi in SNR_BINS]
    out += [("SNR>=30", snr >= 30), ("h 0.7-1.0 SNR>=30", (h >= 0.7) & (snr >= 30))]
    return out


def held_out_coverage(conf, right):
    """Answered and right among the answered when the threshold is chosen on the other half
    of the validation rows (even/odd), both ways pooled: the honest form of coverage_at."""
    idx = np.arange(len(conf))
    answered = hits = 0
    for a, b in [(idx % 2 == 0, idx % 2 == 1), (idx % 2 == 1, idx % 2 == 0)]:
        _, thr = coverage_at(conf[a], right[a])
        m = conf[b] >= thr
        answered += m.sum()
        hits += right[b][m].sum()
    return answered / len(conf), hits / max(answered, 1)


def report(name, pred, conf, va, y):
    right = (pred == y).astype(float)
    cov, thr = coverage_at(conf, right)
    cells = []
    for _, m in bins(va):
        answered = m & (conf >= thr)
        cells.append(
            f"{100 * right[m].mean():5.1f}/{100 * answered.sum() / max(m.sum(), 1):5.1f}"
        )
    fair, fair_right = held_out_coverage(conf, right)
    print(
        f"| {name:34s} | {100 * right.mean():5.1f} | {100 * cov:5.1f} | "
        f"{100 * fair:5.1f} ({100 * fair_right:4.1f}) | " + " | ".join(cells) + " |"
    )
    return right.mean(), cov


def grid_of_right(pred, va, y):
    """Right before rejection by h bin (rows) and matched-filter SNR bin (columns), with counts."""
    h = va["h"].to_numpy()
    snr = va["mf_snr_db"].to_numpy()
    print("\nright before rejection % (wakes), h bins x SNR bins:")
    print("| h \\ SNR | " + " | ".join(f"{lo:g}-{hi:g}" for lo, hi in SNR_BINS) + " |")
    print("|---|" + "---|" * len(SNR_BINS))
    for lo, hi in H_BINS:
        cells = []
        for slo, shi in SNR_BINS:
            m = (h >= lo) & (h < hi) & (snr >= slo) & (snr < shi)
            cells.append(f"{100 * (pred[m] == y[m]).mean():.1f} ({m.sum()})" if m.any() else "-")
        print(f"| {lo}-{hi} | " + " | ".join(cells) + " |")


def per_label_prefix(df, n):
    return df.groupby("label", sort=False).head(n)


def harmonic_levels(va):
    """Median level of each harmonic of the lead above the floor's noise amplitude, dB."""
    sigma = 10 ** (-va["floor_snr_db"].to_numpy() / 20) * NOISE_AMPLITUDE_PER_SIGMA
    measured = np.sqrt(np.mean(va["lead_noise_a1"].to_numpy() ** 2 / sigma**2))
    print(f"\nnoise amplitude check: measured rms / predicted = {measured:.3f}")
    print("\n| bin | wakes | A1 | A2 | A3 above the floor (median dB) |")
    print("|---|---|---|---|---|")
    snr = va["mf_snr_db"].to_numpy()
    h = va["h"].to_numpy()
    for snr_name, high in [("mf SNR >= 30", snr >= 30), ("mf SNR < 30", snr < 30)]:
        for lo, hi in H_BINS:
            m = high & (h >= lo) & (h < hi)
            if not m.any():
                continue
            levels = [
                np.median(
                    20 * np.log10(np.maximum(va[f"lead_clean_a{n}"].to_numpy()[m], 1e-12) / sigma[m])
                )
                for n in (1, 2, 3)
            ]
            print(
                f"| h {lo}-{hi}, {snr_name} | {m.sum()} | "
                + " | ".join(f"{x:.1f}" for x in levels)
                + " |"
            )
    for lo, hi in H_BINS:
        m = (h >= lo) & (h < hi)
        print(f"h {lo}-{hi}: {100 * (snr[m] >= 30).mean():.1f}% of {m.sum()} wakes at mf SNR >= 30 dB")


TREE_SETTINGS = {
    "lr 0.1, 31 leaves (default)": {},
    "lr 0.05, 31 leaves, patience 30": {"learning_rate": 0.05, "n_iter_no_change": 30},
    "lr 0.1, 15 leaves": {"max_leaf_nodes": 15},
    "lr 0.1, depth 4 (16 leaves), l2 1": {"max_depth": 4, "l2_regularization": 1.0},
    "lr 0.1, 63 leaves": {"max_leaf_nodes": 63},
}


def tree_sizes(train, va, features):
    """Boosting's accuracy and coverage against its size, on the 48 features (`--trees`)."""
    y = va["label"].to_numpy()
    xtr, xva = impute(inputs(train, features)["a: 48 shipped"], inputs(va, features)["a: 48 shipped"])
    print("\n| boosting setting | right % | answered at 98% | held-out: answered (right) | size |")
    print("|---|---|---|---|---|")
    for name, extra in TREE_SETTINGS.items():
        make = lambda: HistGradientBoostingClassifier(
            max_iter=600, early_stopping=True, random_state=0, **extra
        )
        scaler = StandardScaler().fit(xtr)
        m = make().fit(scaler.transform(xtr), train["label"].to_numpy())
        p = m.predict_proba(scaler.transform(xva))
        right = (m.classes_[p.argmax(1)] == y).astype(float)
        cov, _ = coverage_at(p.max(1), right)
        fair, fair_right = held_out_coverage(p.max(1), right)
        print(
            f"| {name} | {100 * right.mean():.1f} | {100 * cov:.1f} | "
            f"{100 * fair:.1f} ({100 * fair_right:.1f}) | {size(m)} |",
            flush=True,
        )


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    quick = "--quick" in sys.argv
    focus = "--focus" in sys.argv
    directory = args[0] if args else "target/array_dump"
    train_all, va, weights = load(directory)
    # The table's models learn from 2000 per label (the learning curve from more, if dumped).
    per_label = int(args[1]) if len(args) > 1 else 2000
    train = per_label_prefix(train_all, per_label)
    if "--trees" in sys.argv:
        tree_sizes(train, va, list(weights["feature"]))
        return
    features = list(weights["feature"])
    w = weights["weight"].to_numpy(float)
    y = va["label"].to_numpy()
    print(f"train {len(train)} rows, validation {len(va)} rows, {len(features)} features")
    header = " | ".join(f"{n} right/ans" for n, _ in bins(va))
    print(f"\n| model, inputs | right % | answered at 98% | held-out threshold: answered (right) | {header} |")
    print("|---|---|---|---|" + "---|" * len(bins(va)))

    # kNN on the shipped weights: entries carry every feature, as the builder's.
    for per in [SHIPPED_PER_LABEL, None]:
        lib = train if per is None else per_label_prefix(train, per)
        xl = lib[features].to_numpy(float)
        full = lib[[f"valid_{f}" for f in features]].to_numpy(bool).all(1)
        xq = inputs(va, features)["a: 48 shipped"]
        for k in [11, 15]:
            t0 = time.time()
            pred, conf = knn(xl[full], lib["label"].to_numpy()[full], xq, w, k)
            size = "all" if per is None else per
            report(f"kNN k {k}, {full.sum()} entries ({size}/label)", pred, conf, va, y)
            print(f"  ({time.time() - t0:.0f} s)", file=sys.stderr)

    best = (0.0, None)
    xtr_sets, xva_sets = inputs(train, features), inputs(va, features)
    ytr = train["label"].to_numpy()
    for set_name in xtr_sets:
        xtr, xva = impute(xtr_sets[set_name], xva_sets[set_name])
        for model_name, make in models(quick).items():
            # Softmax on the first two sets only; --focus: the MLP and boosting on a, d, e.
            if set_name[0] not in "ab" and model_name == "softmax":
                continue
            if focus and (set_name[0] not in "ade" or model_name == "softmax"):
                continue
            t0 = time.time()
            pred, conf = fit_score(make, xtr, ytr, xva)
            acc, cov = report(f"{model_name}, {set_name}", pred, conf, va, y)
            print(f"  ({time.time() - t0:.0f} s)", file=sys.stderr)
            if cov > best[0]:
                best = (cov, (model_name, set_name, pred))

    model_name, set_name, pred = best[1]
    print(f"\nbest at 98%: {model_name}, {set_name}; confusion (rows truth, columns answer):")
    print("| truth | " + " | ".join(LABELS) + " |")
    print("|---|" + "---|" * len(LABELS))
    for t in LABELS:
        row = [int(((y == t) & (pred == p)).sum()) for p in LABELS]
        print(f"| {t} | " + " | ".join(map(str, row)) + " |")

    grid_of_right(pred, va, y)
    near = (va["h"].to_numpy() < 0.4) & (va["mf_snr_db"].to_numpy() >= 40)
    print("\nconfusion at h 0.1-0.4 and SNR >= 40 dB (rows truth):")
    for t in LABELS:
        row = [int(((y == t) & (pred == p) & near).sum()) for p in LABELS]
        print(f"| {t} | " + " | ".join(map(str, row)) + " |")

    print(f"\nlearning curve of {model_name}, {set_name}:")
    print("| train per label | right % | answered at 98% |")
    print("|---|---|---|")
    make = models(quick)[model_name]
    most = int(train_all["label"].value_counts().min()) // 100 * 100
    for per in sorted({p for p in [500, 1000, 2000, 4000] if p <= most} | {most}):
        sub = per_label_prefix(train_all, per)
        xtr, xva = impute(inputs(sub, features)[set_name], xva_sets[set_name])
        p, conf = fit_score(make, xtr, sub["label"].to_numpy(), xva)
        right = (p == y).astype(float)
        cov, _ = coverage_at(conf, right)
        print(f"| {per} | {100 * right.mean():.1f} | {100 * cov:.1f} |")

    harmonic_levels(va)


if __name__ == "__main__":
    main()
