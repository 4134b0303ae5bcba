#pragma once
// Named columns of a state struct, walked by one list: hashing, checkpoints
// and file I/O all use it, so a new column is added in one place. A struct
// derives from Fields<Itself> and defines
//     template <class Self, class Visitor> static void visit_fields(Self&, Visitor&);
// calling visit("name", self.column) for each column.
namespace gouge {

template <class Derived>
struct Fields {
    template <class Visitor>
    void for_each_field(Visitor&& visit) {
        Derived::visit_fields(static_cast<Derived&>(*this), visit);
    }
    template <class Visitor>
    void for_each_field(Visitor&& visit) const {
        Derived::visit_fields(static_cast<const Derived&>(*this), visit);
    }
};

}  // namespace gouge
