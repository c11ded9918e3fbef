//! The come-to-me world's cost: one 20 ms step (body, human, head camera, Kinect with
//! delay line, both observations), and one whole expert episode.

use ambit_come_to_me::{
    ComeToMeTask, ComeToMeWorld, Condition, ExpertConfig, ExpertPolicy, TaskConfig, WalkVelocity,
    WorldConfig, run_episode,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let wc = WorldConfig::default();
    let task = ComeToMeTask::new(TaskConfig::default(), &wc).unwrap();
    let spec = task.episode(0).unwrap();
    let mut world = ComeToMeWorld::new(wc, &spec).unwrap();
    let mut k = 0u64;
    c.bench_function("task/world_step", |b| {
        b.iter(|| {
            k += 1;
            // Reset now and then so the robot stays in the scene (amortised: 1 in 3000).
            if k.is_multiple_of(3000) {
                world.reset(&spec);
            }
            let turn = if (k / 500).is_multiple_of(2) {
                0.3
            } else {
                -0.3
            };
            world.step(black_box(WalkVelocity::new(0.05, 0.0, turn)));
            black_box(world.observation(Condition::Context));
        })
    });
    let mut expert = ExpertPolicy::new(
        ExpertConfig::default(),
        world.limits(),
        world.accel_limits(),
        wc.dt_s,
    );
    for condition in Condition::BOTH {
        c.bench_function(&format!("task/expert_episode_{}", condition.name()), |b| {
            b.iter(|| {
                world.reset(&spec);
                expert.reset();
                let o = run_episode(&mut world, &task, condition, &mut |ob| expert.act(ob));
                assert!(o.success_only());
                black_box(o)
            })
        });
    }
}

criterion_group! { name = task_world; config = Criterion::default().sample_size(30); targets = benches }
criterion_main!(task_world);
