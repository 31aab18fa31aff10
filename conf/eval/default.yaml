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
  # lost_frames (HMM and FHMM features): drop the frames the tracker flagged lost (it coasts there;
  # a sequence keeps all if fewer than two would remain) | keep. The QNT's is qnt.lost_frames.
  lost_frames: drop
  # sides (HMM and FHMM features): tracked (the tracker's left/right labels) | sorted (per frame the arm and
  # the thigh raised further from hanging down first, as the QNT's qnt.sides = sorted: the same help for
  # every method). HMM, 50 permutations, 5 tracker seeds, tracked -> sorted: real Weizmann S2 80.2 +- 2.8 ->
  # 81.6 +- 1.7, all 10 67.3 +- 5.5 -> 71.9 +- 2.6, real KTH S1 45.7 +- 3.1 -> 47.1 +- 6.0; synthetic N=400,
  # tracker seeds 0-2, s1/s2/s3 90.4/97.2/91.8 -> 87.6/98.0/90.1. Sorted because the QNT's are (the same input
  # for both), not for the figures.
  sides: sorted
# Fuzzy HMM baseline (fqhma/recognition/baselines/fhmm.py), same states/codebook/iterations as `hmm`:
fhmm:
  # Sugeno lambda values tried (> -1; 0 is the HMM), chosen by inner cross-validation on training subjects,
  # ties to the smallest |lambda|. With a single training subject (Table VII; 1 % of any set here, 20 % of a
  # small one) there is no other subject to validate on, so lambda is chosen by resubstitution, where every
  # value is right on every training sequence (the synthetic and real sets here, 2026-12-22): lambda = 0 wins
  # and the FHMM's figure is the HMM's.
  lambdas: [-0.5, 0.0, 1.0, 4.0]
  # at most this many inner folds over the training subjects.
  inner_folds: 3
# Bobick & Davis MEI/MHI baseline (fqhma/recognition/baselines/mhi.py):
mhi:
  # motion history duration tau (frames),
  tau: 20
  # covariance shrinkage towards its mean variance, in [0, 1].
  shrinkage: 0.1
