"""The paper's published figures (Tables II-X of Sec. IV), percent unless said otherwise."""

#: Tables III-X: correct classification rates per table, particle count and class; VI-VIII per method and
#: training fraction (1, 20, 50 %); X per method at the paper's T.
PAPER = {
    "III": {400: {"walk": 80, "run": 81, "jog": 92}, 800: {"walk": 82, "run": 81, "jog": 92},
            2000: {"walk": 80, "run": 81, "jog": 93}},
    "IV": {n: {c: 100 for c in ("bend", "walk", "jack", "jump", "wave1", "wave2")} for n in (400, 800, 2000)},
    "V": {n: {"walk": 86, "run": 81, "jog": 92, "wave1": 100, "wave2": 100} for n in (400, 800, 2000)},
    "auc": {"jog": 0.966026, "run": 0.923142, "walk": 0.957291},
    "VI": {"s1": {"hmm": (54, 75, 77), "fhmm": (58, 77, 78), "qnt": 85},
           "s2": {"hmm": (62, 88, 91), "fhmm": (70, 91, 100), "qnt": 100},
           "s3": {"hmm": (68, 72, 72), "fhmm": (75, 78, 82), "qnt": 88}},
    "VII": {"s1": {"hmm": (54, 38, 88), "fhmm": (62, 45, 88), "qnt": (85, 84, 86)},
            "s2": {"hmm": (75, 64, 98), "fhmm": (84, 72, 100), "qnt": (100, 100, 100)},
            "s3": {"hmm": (67, 32, 80), "fhmm": (69, 36, 84), "qnt": (88, 88, 88)}},
    "VIII": {"s1": {"hmm": (38, 78, 82), "fhmm": (39, 81, 83), "qnt": 85},
             "s2": {"hmm": (61, 80, 88), "fhmm": (72, 93, 100), "qnt": 100},
             "s3": {"hmm": (54, 83, 88), "fhmm": (51, 84, 88), "qnt": 88}},
    "X": {"s1": {"T": 3, "hmm": 82, "fhmm": 83, "qnt": 85}, "s2": {"T": 6, "hmm": 88, "fhmm": 100, "qnt": 100},
          "s3": {"T": 3, "hmm": 88, "fhmm": 88, "qnt": 88}},
    "time_per_recognition_s": 0.010591,
}

#: Table II of the paper: error rate (%) before -> after quantisation; its "thigh" is our hip.
PAPER_TABLE_II = {800: {"hip": (6.5, 0.0), "knee": (15.6, 0.0)}, 2000: {"hip": (5.1, 0.0), "knee": (7.5, 0.0)}}
