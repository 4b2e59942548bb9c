"""What users read: tables, figures, single-robot and single-pose reports, the paper comparison."""
