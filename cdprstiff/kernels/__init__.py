"""Pure, batched numerics: poses in; Jacobian, stiffness, workspace tests and margins out."""
