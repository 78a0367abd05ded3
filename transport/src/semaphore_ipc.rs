//! An iceoryx2 service type that is `ipc::Service` in every respect but two: its events
//! are POSIX semaphores in shared memory (iceoryx2-cal's `SemaphoreShmCountingBitSet`)
//! instead of a Unix datagram per notification, and its node counter is a file in the
//! run's private root (see [`crate::datagram_ipc`]).
//!
//! A semaphore post to a listener that is not waiting is an atomic add in user space, and a
//! wake-up is a futex wake: on the bench's 2-core VM a hand-off costs about 1 µs on one core
//! against 4 µs for a datagram, which also costs several `fcntl`/`setsockopt` calls per
//! wait. What it cannot do: a semaphore has no file descriptor, so such a listener cannot
//! join a WaitSet, and its `timed_wait` polls. The bench waits with `blocking_wait` only
//! and wakes a waiting master with a watchdog's notification instead of a timeout.
//!
//! iceoryx2 0.10 offers the semaphore events only through its doc-hidden
//! `service::internal::ServiceInternal` trait; the crate is pinned to `=0.10.0` for that
//! reason. Processes of one run must all use the same service type: components written
//! against the public `ipc::Service` (the Python and C bindings) join runs whose events
//! are datagrams (see [`crate::wait::EventFlavor`]).

use core::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;

/// `ipc::Service` with semaphore events.
#[derive(Debug, Clone)]
pub struct Service {}

impl iceoryx2::service::Service for Service {
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::file::Storage<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = event::SemaphoreShmCountingBitSet;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> =
        arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<KeyType>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl iceoryx2::service::internal::ServiceInternal<Service> for Service {}
