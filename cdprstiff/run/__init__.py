"""Running sweeps: grids cut into chunks, executors that run them, the HDF5 store, design studies."""
