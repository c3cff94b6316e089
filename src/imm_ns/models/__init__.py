"""The models: IMM (exact, Secs. 2-5) and IHS (first Sonine, Appendix B), one function per equation,
and everything they share (parameters, variants, numerics, the assembled steady coefficients)."""
