//! SVG plots (placeholder until the plot writer lands).
