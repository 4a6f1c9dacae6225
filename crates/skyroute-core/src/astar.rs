//! The one A* engine (placeholder: written by the grid-search work).
