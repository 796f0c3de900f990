"""Config of the depth student and of its multi-teacher DAgger distillation (``squid/scripts/distill.py``).

Plain nested classes as in legged_gym; every field can be overridden with ``train.<path>=value`` on the command
line. The teachers' own model sizes and observation groups come from their saved run configs, not from here.
"""

from __future__ import annotations

from legged_gym_style_configs.base.legged_robot_config import BaseConfig


class SquidStudentCfg(BaseConfig):
    """Student sizes, DAgger hyper-parameters, class-balanced buffer, beta schedule and run settings."""

    seed = 1  # each process seeds with seed + rank

    class obs:
        student_groups = ["student"]  # 1-D groups the student reads (proprioception without base linear velocity)
        depth_group = "depth"  # (N, 1, 48, 64) depth image (TunnelRobot: normalised to [0, 1] over 0.1-3 m)
        class_group = "tunnel_class"  # (N, 1) int64 index into squid.tunnels.TUNNEL_CLASSES

    class student:
        cnn_channels = [16, 32, 32]
        cnn_kernel_sizes = [5, 3, 3]  # [px]
        cnn_strides = [2, 2, 2]  # [px]
        depth_latent_dim = 64
        rnn_hidden_dim = 256  # GRU state size
        rnn_num_layers = 1
        mlp_hidden_dims = [256, 128]
        activation = "elu"
        obs_normalization = True  # empirical normalisation of the proprioception (never of depth)
        # the model clips its depth input to [min, max] and maps it to [0, 1]; TunnelRobot already gives depth
        # normalised to [0, 1] (DepthAugmentation, normalize=True), so the defaults are the identity; for an env or
        # robot driver that gives metres use [0.1, 3.0] (the camera's range) and the export takes metres too
        depth_min_range = 0.0
        depth_max_range = 1.0

    class depth_augmentation:
        # TunnelRobot augments depth itself, in metres before normalising (env.depth.augment=True, its default):
        # keep this off there. Turn it on for an env that gives clean depth: the DAgger algorithm then augments
        # the student's depth before it acts and before the chunk is stored (values in the env's depth unit)
        enabled = False
        noise = True
        noise_std = 0.0033  # 1 cm of a 3 m normalised range
        noise_std_quadratic = 0.0
        pixel_dropout = True
        pixel_dropout_prob = 0.01
        patch_dropout = True
        patch_dropout_prob = 0.1  # probability that an image gets one dropped rectangle
        patch_size_min = [2, 2]  # [px] (rows, cols)
        patch_size_max = [12, 16]  # [px] (rows, cols)
        dropout_fill = "zero"  # "zero" (0 m, what RealSense reports) or "max"
        min_range = 0.0  # used by dropout_fill="max" (the env's depth unit)
        max_range = 1.0
        clip = False  # the student clips and normalises itself
        normalize = False

    class algorithm:
        class_name = "DAgger"  # as in rsl-rl configs: play/evaluate tell student runs from PPO runs by it
        learning_rate = 5.0e-4
        num_mini_batches = 8  # balanced mini-batches drawn from the buffer per iteration (4 until 2026-12-17: each
        # chunk was sampled about once in the 8 iterations it stays in the buffer)
        mini_batch_chunks = 256  # chunks per mini-batch (each chunk_length steps)
        gradient_length = 24  # [steps] truncated-BPTT window (one gradient step per window)
        burn_in_steps = 0  # [steps] at a chunk start that only warm the GRU up (no loss)
        max_grad_norm = 1.0
        loss_type = "mse"  # "mse" or "huber"
        huber_delta = 1.0

    class buffer:
        # chunks in the aggregated dataset (all classes); a 24-step chunk of 48x64 float16 depth is ~150 kB, so
        # 32768 chunks are ~5 GB: the last 8 iterations of 4096 envs
        capacity = 32768
        chunk_length = 24  # [steps]; runner.num_steps_per_env must be a multiple
        class_shares = []  # fixed share per class in TUNNEL_CLASSES order; [] = equal over runner.tunnel_classes
        device = ""  # "" = the learner's device

    class beta:
        schedule = "error"  # "constant", "linear", "exponential" or "error" (decays on the action error)
        initial = 1.0  # probability that the teacher's action is executed at iteration 0
        final = 0.0
        decay_iterations = 100  # linear: iterations to reach final
        decay_rate = 0.95  # exponential: factor per iteration; error: factor while the action error is small
        error_threshold = 0.2  # error: mean |student - teacher| action at or below which beta decays at decay_rate
        slow_decay_rate = 0.995  # error: factor per iteration while the action error is above the threshold

    class runner:
        num_steps_per_env = 24  # [steps] rollout per iteration
        max_iterations = 1021  # the committed student's env-steps at 4096 envs (tunnel_config.COMMITTED_ITERATIONS)
        save_interval = 50
        experiment_name = "squid_student"
        run_name = ""
        resume = False
        load_run = -1  # -1 = latest run folder
        checkpoint = -1  # -1 = latest model_<it>.pt
        resumed_from = ""  # set by --resume: the checkpoint this run continued (recorded in its config.json)
        logger = "tensorboard"
        # True: the last checkpoint of each distill.py call also holds the envs' exact state and the GRU states
        # (~33 kB per env with depth: ~135 MB at 4096 envs), so that --resume continues the envs; the aggregated
        # buffer is never saved, so DAgger does not resume bit for bit (docs/TRAINING.md)
        exact_resume = False
        tunnel_classes = ["triangle", "circle", "half_circle", "gap"]  # classes distilled; one teacher each
        single_teacher = ""  # ablation: a class name (e.g. "circle") whose expert supervises every class
        # Table IV's expert ablations: "two_layer_map" or "no_procedural_generation" distils from the
        # squid_<class>_<ablation> experts (with env.height_scan.ceiling_layer=True for the two-layer ones);
        # "" from the full SQUID's, skipping ablation experts found beside them (docs/DISTILLATION.md)
        teacher_ablation = ""
        teachers = []  # teacher checkpoints (distill.py --teachers resolves them and records them here)
        export_on_finish = True  # TorchScript + ONNX of the student in <run>/exported
        # share of the envs that always execute the student, and as many that always execute the teacher (beta
        # ignored there): their success per class over the last 10 iterations is logged as
        # DAgger/<class>/{student,teacher}_success, the student against its teacher on the same courses
        monitor_fraction = 0.0625
