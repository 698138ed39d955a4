"""What every stage uses: array geometry and frames, the configuration machinery, the errors."""
