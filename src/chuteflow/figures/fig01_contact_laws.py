"""Fig. 1: the contact laws, drawn from the law's parameters.

(a) adhesive Signorini graph: normal force N against the gap g; N ≥ −F_c while the bond holds
(gap up to ℓ_r), N = 0 for an open contact. (b) Coulomb graph: tangential force T against the
sliding velocity, |T| ≤ μ N.
"""
from . import style


def plot(inputs, mu=0.2, k_r=5e-4, bog=30.0, **_):
    fig, (a, b) = style.figure("double", 2.3, ncols=2)
    Fc = 1.0  # forces in units of F_c
    lr = 0.25  # ℓ_r drawn exaggerated, in units of the axis
    a.plot([0, 0], [0, 2.0], "k", lw=1.6)
    a.plot([0, lr], [-Fc, -Fc], "k", lw=1.6)
    a.plot([lr, lr], [-Fc, 0], "k:", lw=1.0)
    a.plot([lr, 1.0], [0, 0], "k", lw=1.6)
    a.plot([0, 0], [-Fc, 0], "k", lw=1.6)
    a.axhline(0, color="0.6", lw=0.5)
    a.axvline(0, color="0.6", lw=0.5)
    a.annotate(r"$-F_c = -\mathrm{Bo}_g\, m_{ij}\, g$", (0.02, -Fc), (0.35, -0.6),
               arrowprops=dict(arrowstyle="->", lw=0.6))
    a.annotate(r"$\ell_r = k_r d$", (lr, -0.05), (0.45, 0.6), arrowprops=dict(arrowstyle="->", lw=0.6))
    a.set(xlabel="gap $g$", ylabel="normal force $N$", xlim=(-0.3, 1.0), ylim=(-1.5, 2.0),
          xticks=[], yticks=[])
    a.set_title(f"adhesive Signorini, k_r = {k_r:g}", loc="right")
    style.panel_label(a, "a")
    N = 1.0
    b.plot([-1, 0], [mu * N, mu * N], "k", lw=1.6)
    b.plot([0, 0], [mu * N, -mu * N], "k", lw=1.6)
    b.plot([0, 1], [-mu * N, -mu * N], "k", lw=1.6)
    b.axhline(0, color="0.6", lw=0.5)
    b.axvline(0, color="0.6", lw=0.5)
    b.text(-0.95, mu * N + 0.02, r"$\mu N$", va="bottom")
    b.text(0.35, -mu * N - 0.02, r"$-\mu N$", va="top")
    b.set(xlabel="sliding velocity $u_t$", ylabel="tangential force $T$", xlim=(-1, 1),
          ylim=(-0.4, 0.4), xticks=[], yticks=[])
    b.set_title(f"Coulomb friction, μ = {mu:g}", loc="right")
    style.panel_label(b, "b")
    return fig
