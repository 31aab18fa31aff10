# Evaluation protocol (stage `evaluate`, fqhma/evaluation/protocol.py; paper Sec. III-B/C, docs/paper-reading.md §7).
# Seed of the subject-disjoint random permutations (the same splits for every method).
seed: 0
# Number of random permutations of training and test subjects (the paper: 50).
permutations: 50
# Fraction of the training-environment subjects that train (at least one; at least one left to test).
train_fraction: 0.5
# Training fractions of Table VI (1 % means one subject), each run with `permutations` splits.
train_fractions: [0.01, 0.2, 0.5]
# Recognisers to evaluate: qnt (the paper's), hmm, fhmm (its baselines), mhi (Bobick & Davis).
methods: [qnt, hmm, fhmm, mhi]
# Parallel worker processes for the splits (joblib); 1 = in process.
n_jobs: 2
# Score of a claimed class in the verification ROCs (Fig. 9, leave-one-subject-out): rival (its score
# minus the best other class's; docs/decisions.md#verification) | distance (its score alone).
verification: rival
# Discrete HMM baseline (fqhma/recognition/baselines/hmm.py): left-right hidden states per class (the paper: 4),
hmm:
  n_states: 4
  # k-means codebook size (discrete symbols of the per-frame track features),
  codebook_size: 64
  # Baum-Welch iterations at most and the log-likelihood gain that stops it earlier,
  n_iter: 20
  tol: 0.01
  # pseudocount added to expected emission counts (unseen symbols keep a non-zero probability).
  pseudocount: 0.1
  # lost_frames (HMM and FHMM features): drop (the frames the tracker flagged lost; a sequence keeps all if
  # fewer than two would remain; ours: docs/decisions.md#lost-frames) | keep. The QNT's is qnt.lost_frames.
  lost_frames: drop
  # sides (HMM and FHMM features): tracked (the tracker's labels) | sorted (per frame, as qnt.sides = sorted;
  # ours: docs/decisions.md#hmm-sides)
  sides: sorted
# Fuzzy HMM baseline (fqhma/recognition/baselines/fhmm.py), same states/codebook/iterations as `hmm`:
fhmm:
  # Sugeno lambda values tried (> -1; 0 is the HMM), chosen by inner cross-validation on the training
  # subjects, ties to the smallest |lambda|; with one training subject by resubstitution
  # (docs/decisions.md#paper-silent).
  lambdas: [-0.5, 0.0, 1.0, 4.0]
  # at most this many inner folds over the training subjects.
  inner_folds: 3
# Bobick & Davis MEI/MHI baseline (fqhma/recognition/baselines/mhi.py):
mhi:
  # motion history duration tau (frames),
  tau: 20
  # covariance shrinkage towards its mean variance, in [0, 1].
  shrinkage: 0.1
