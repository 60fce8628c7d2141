"""Analysis of trials: metrics (the paper's claims), plots (Fig. 9), the model report, sweeps."""
