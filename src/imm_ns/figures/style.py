"""The look shared by every figure kind: matplotlib rc settings in the style of the paper's figures."""

RC = {
    "font.family": "serif",
    "font.serif": ["DejaVu Serif"],
    "mathtext.fontset": "cm",
    "font.size": 10,
    "axes.labelsize": 12,
    "legend.fontsize": 9,
    "legend.frameon": True,           # an opaque background: no curve runs through an entry
    "legend.framealpha": 0.9,
    "legend.edgecolor": "0.8",
    "legend.fancybox": False,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "lines.linewidth": 1.5,
    "savefig.dpi": 200,
}
