"""Behaviour cloning in PyTorch: imitate unscene's shortest-path expert from depth and the
point goal, then run the policy in held-out houses, record it and render its video.
    /usr/bin/python3 bc_policy.py OUT [TRAIN_EPISODES=60] [EPOCHS=1000]   (docs/python.md)"""
import sys
import numpy as np
import torch
import unscene

out = sys.argv[1]
n_train, epochs = (int(a) for a in (sys.argv[2:] + ["60", "1000"])[:2])
torch.manual_seed(0), torch.set_num_threads(1)

def features(obs):  # 8 x 8 depth, the distance and direction to the goal, the last action
    rho, phi = obs["pointgoal_with_gps_compass"]
    depth = torch.from_numpy(obs["depth"][::8, ::8, 0].copy()).flatten()
    goal = torch.tensor([min(rho, 10) / 10, np.cos(phi), np.sin(phi)], dtype=torch.float32)
    previous = torch.zeros(4)  # without it the policy dithers left and right at walls
    if obs.previous_action:
        previous[unscene.ACTIONS.index(obs.previous_action)] = 1
    return torch.cat([depth, goal, previous])

houses = unscene.houses.generate("train", count=max(1, n_train // 10), seed=3)
X, Y = [], []
for episode in unscene.episodes.generate(houses, count=n_train, seed=1):
    env = unscene.Env(houses[episode.scene_id], renderer="embree", resolution=64)
    expert, obs = unscene.make_agent("shortest-path", env), env.reset(episode)
    expert.reset(obs)
    while not env.episode_over:
        action = expert.act(obs)
        X.append(features(obs)), Y.append(unscene.ACTIONS.index(action))
        obs = env.step(action)
X, Y = torch.stack(X), torch.tensor(Y)

policy = torch.nn.Sequential(torch.nn.Linear(71, 64), torch.nn.ReLU(), torch.nn.Linear(64, 4))
optimiser = torch.optim.Adam(policy.parameters(), lr=3e-3)
for epoch in range(epochs):
    loss = torch.nn.functional.cross_entropy(policy(X), Y)
    optimiser.zero_grad(), loss.backward(), optimiser.step()
accuracy = (policy(X).argmax(1) == Y).float().mean().item()
print(f"{len(Y)} expert steps, loss {loss.item():.3f}, accuracy {accuracy:.3f}, "
      f"most common action {np.bincount(Y.numpy()).max() / len(Y):.3f}")

val = unscene.houses.generate("val", count=2, seed=7)
with unscene.Recorder(out, val, agent="bc-policy", config={"episodes": n_train}, overwrite=True) as rec:
    for episode in unscene.episodes.generate(val, count=4, seed=1):
        env = unscene.Env(val[episode.scene_id], renderer="embree", resolution=64, max_steps=200)
        obs = env.reset(episode)
        rec.start_episode(env)
        while not env.episode_over:
            with torch.no_grad():
                p = torch.softmax(policy(features(obs)), 0)
            obs = env.step(int(p.argmax()))
            rec.log_step(int(p.argmax()), debug={"scalars": {"p_stop": float(p[0])}})
        rec.end_episode()
print("summary", rec.close(), "frames", unscene.render(out, episode.episode_id))
