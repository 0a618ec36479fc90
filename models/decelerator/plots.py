"""The figures of a solved decelerator: Figs. 5-7 of [decelerator-FE] and the deformed wing."""
from __future__ import annotations


def plot(case, system, sol, out):
    """Figs. 5-7 of [decelerator-FE] (deformation, aerodynamic environment,
    loading per strip) and a 3-D view of the deformed wing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = system.profile_table(sol.x_vec, sol.p_vec)
    nodes = system.table("nodes", sol.x_vec, sol.p_vec).to_numpy(float)
    fig = plt.figure(figsize=(13, 8))
    r = df["span_position_m"]
    ax = fig.add_subplot(2, 3, 1)
    ax.plot(r, df["midchord_ordinate_m"], "o-")
    ax.set_ylabel("mid-chord ordinate [m]")
    ax.set_title("Fig. 5: deformation")
    ax2 = ax.twinx()
    ax2.plot(r, df["twist_deg"], "s--", color="C1")
    ax2.set_ylabel("twist [deg], LE up")
    ax = fig.add_subplot(2, 3, 2)
    ax.plot(r, df["V_N_m_s"], "o-", label="V_N")
    ax.plot(r, df["V_T_m_s"], "s-", label="V_T")
    ax.plot(r, df["w_cb_m_s"], "^-", label="w_CB")
    ax.legend()
    ax.set_title("Fig. 6: section velocities [m/s]")
    ax2 = ax.twinx()
    ax2.plot(r, df["alpha_deg"], "k--")
    ax2.set_ylabel("alpha [deg]")
    ax = fig.add_subplot(2, 3, 3)
    ax.plot(r, df["cl"], "o-", label="C_l")
    ax.plot(r, df["cd"], "s-", label="C_d")
    ax.legend()
    ax.set_title("Fig. 7: section coefficients")
    ax = fig.add_subplot(2, 3, 4)
    ax.plot(r, df["lift_per_span_n_m"], "o-", label="lift")
    ax.plot(r, df["drag_per_span_n_m"], "s-", label="drag")
    ax.legend()
    ax.set_xlabel("span position from root [m]")
    ax.set_ylabel("load per span [N/m]")
    ax = fig.add_subplot(2, 3, (5, 6), projection="3d")
    Nc, Ns = system.info["Nc"], system.info["Ns"]
    X = nodes[:, 2].reshape(Nc, Ns)
    Y = nodes[:, 3].reshape(Nc, Ns)
    Z = nodes[:, 4].reshape(Nc, Ns)
    ax.plot_wireframe(X, Y, Z, color="C0")
    ax.set_xlabel("x1 [m]")
    ax.set_ylabel("y1 [m]")
    ax.set_zlabel("z1 [m]")
    ax.set_title("deformed wing, centerbody axes")
    o = sol.outputs
    fig.suptitle(f"{case.name}: spin {o['spin_rate_hz']:.2f} Hz, sink {o['sink_rate_ft_s']:.1f} ft/s, "
                 f"cone {o['cone_angle_deg']:.1f} deg")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
