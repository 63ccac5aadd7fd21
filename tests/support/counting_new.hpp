#pragma once
// Replaces the global operator new/delete with versions that count allocations per thread
// (tAllocations). Include in exactly ONE source file of a test executable.
#include <cstdint>
#include <cstdlib>
#include <new>

namespace {
thread_local std::uint64_t tAllocations = 0;

void* countedAlloc(std::size_t n)
{
    ++tAllocations;
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void* countedAlignedAlloc(std::size_t n, std::size_t align)
{
    ++tAllocations;
    const std::size_t size = ((n ? n : 1) + align - 1) / align * align;
    if (void* p = std::aligned_alloc(align, size)) return p;
    throw std::bad_alloc();
}
} // namespace

void* operator new(std::size_t n)
{
    return countedAlloc(n);
}
void* operator new[](std::size_t n)
{
    return countedAlloc(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept
{
    ++tAllocations;
    return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept
{
    ++tAllocations;
    return std::malloc(n ? n : 1);
}
void* operator new(std::size_t n, std::align_val_t a)
{
    return countedAlignedAlloc(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a)
{
    return countedAlignedAlloc(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept
{
    std::free(p);
}
void operator delete[](void* p) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept
{
    std::free(p);
}
