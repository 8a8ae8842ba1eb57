"""Settlement forecasts of a finished study, and the line's maintenance plan."""
