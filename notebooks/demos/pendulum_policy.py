# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # The pendulum policy learned at δt
#
# $$\text{Q-learning: } Q \leftarrow Q + \alpha\,[\,r\,\delta t + \gamma^{\delta t} \max_b Q(s', b) - Q\,]$$
#
# $$\text{advantage updating: } \delta = r + \frac{\gamma^{\delta t} V(s') - V(s)}{\delta t} - A(s, a), \quad V \mathrel{+}= \alpha_V\,\delta t\,\delta, \quad A \mathrel{+}= \alpha_A\,\delta t\,\delta$$
#
# Q-learning and advantage updating, each with ε-greedy or held exploration, learn to swing the
# pendulum up from the same physical experience (3 runs × 32 pendulums × 40 s) at the δt you
# choose, with the `dt-robustness` experiment's settings. Left: a run's greedy torque over the
# phase space, with its rollout from hanging down; middle: the policy optimal for a 64 × 51 grid
# MDP of the pendulum at that δt (exact for the grid MDP; its own rollouts score it in the pendulum);
# right: both rollouts, angle from upright against time. Run the cell (Shift-Enter); a δt is
# trained on its first visit (a progress bar; about 15 s of computing at δt = 0.002 s,
# measured on a 2-core machine, and longer when the machine is busy), then every control only
# redraws. "train every δt" prepares all five before the lecture.

# %%
from IPython.display import display

from qlearn_edu.widgets import pendulum_policy

demo = pendulum_policy(dt=0.05)
display(demo)

# %% [markdown]
# **To show:** compare the learned map with the grid-DP policy's at δt = 0.05 s, then move δt to
# 0.002 s and compare again, for each learner and exploration; flip through the runs. The status
# line gives each run's score (reward per second from seven starts) against the grid-DP policy's
# and zero torque, computed from the runs shown — read the numbers before drawing a conclusion.

# %%
# Optional: set the controls from code (the picture above updates), e.g. to prepare a slide.
demo.controls["method"].value = "Q-learning"
demo.controls["exploration"].value = "epsilon-greedy"
demo.controls["dt"].value = 0.02
print(demo.status_text)
