//! iceoryx2's `ipc::Service` (Unix-datagram events, what iceoryx2's other-language
//! bindings speak) in every respect but one: its node counter, the one segment iceoryx2
//! keeps per file prefix, is a file in the run's private root folder instead of a
//! shared-memory segment in `/dev/shm`. iceoryx2 makes that segment writable by every
//! user on purpose (`enable_global_access`, so that anyone may clean up), and a process
//! of another user that opened it in the moment before the run took the permissions
//! back kept a writable handle and could make the run fail. In the root (mode 0700) it
//! is out of every other user's reach from the first moment.
//!
//! The counter only numbers the nodes of one prefix, and a node's id also holds its pid
//! and creation time, so a component built on the plain `ipc::Service` (the Python
//! binding), which keeps a counter of its own in `/dev/shm`, joins the same run.

use core::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;

/// `ipc::Service` with its node counter in the run's root.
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
    type Event = event::recommended::Ipc;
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
