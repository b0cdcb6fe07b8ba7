//! Generated code for every model in `models/`, included exactly as a user would.
